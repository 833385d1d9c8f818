puppet_test(annotation_tests LABEL unit
  SOURCES DocumentTest.cpp ImportAdTest.cpp
  DEPS puppet::annotation puppet::image nlohmann_json::nlohmann_json)
