# Motion: BVH parsing throughput, forward kinematics and clip sampling per frame.
puppet_benchmark(motion_bench
  SOURCES MotionBench.cpp ${PROJECT_SOURCE_DIR}/tests/motion/Synthetic.cpp
  DEPS puppet::motion)
if(TARGET motion_bench)
  target_include_directories(motion_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/motion)
endif()
