puppet_test(annotation_tests LABEL unit
  SOURCES CuesTest.cpp DocumentTest.cpp ImportAdTest.cpp EditTest.cpp SkeletonTest.cpp
  DEPS puppet::annotation puppet::image nlohmann_json::nlohmann_json)
puppet_test(understanding_tests LABEL unit
  SOURCES UnderstandTest.cpp
  DEPS puppet::annotation puppet::image yaml-cpp)
