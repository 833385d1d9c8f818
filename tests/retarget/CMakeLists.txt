puppet_test(retarget_tests LABEL unit SOURCES ProjectionPlaneTest.cpp RetargetTest.cpp DEPS puppet::retarget)
