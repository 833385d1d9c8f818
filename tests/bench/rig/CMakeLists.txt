puppet_benchmark(rig_bench
  SOURCES RigBench.cpp
  DEPS puppet::rig puppet::annotation puppet::deform)
