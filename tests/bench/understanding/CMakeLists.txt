puppet_benchmark(understanding_bench
  SOURCES UnderstandBench.cpp
  DEPS puppet::annotation puppet::image)
if(TARGET understanding_bench)
  target_include_directories(understanding_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/image)
endif()
