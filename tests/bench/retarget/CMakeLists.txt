if(TARGET puppet::scene AND TARGET puppet::rig AND TARGET puppet::annotation)
  puppet_benchmark(retarget_bench
    SOURCES RetargetBench.cpp
    DEPS puppet::scene puppet::retarget puppet::rig puppet::motion puppet::annotation)
endif()
