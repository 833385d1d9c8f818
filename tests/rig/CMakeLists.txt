puppet_test(triangulate_tests LABEL unit
  SOURCES TriangulateTest.cpp
  DEPS puppet::triangulate glm::glm)
