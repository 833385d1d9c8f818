puppet_test(triangulate_tests LABEL unit
  SOURCES TriangulateTest.cpp
  DEPS puppet::triangulate glm::glm)
puppet_test(rig_tests LABEL unit
  SOURCES RigTest.cpp RigFileTest.cpp RealRigTest.cpp
  DEPS puppet::rig puppet::annotation)
