puppet_test(base_tests LABEL unit
  SOURCES BinaryIOTest.cpp ImageHeaderTest.cpp JointsTest.cpp TextTest.cpp
  DEPS puppet::base)
