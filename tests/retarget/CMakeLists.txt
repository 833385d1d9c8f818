puppet_test(retarget_tests LABEL unit SOURCES ProjectionPlaneTest.cpp RetargetTest.cpp DEPS puppet::retarget)
if(TARGET puppet::motion)
  puppet_test(retarget_loop_tests LABEL unit
    SOURCES LoopTest.cpp
    DEPS puppet::retarget puppet::motion)
endif()
if(TARGET puppet::motion AND TARGET puppet::annotation)
  puppet_test(retarget_realclip_tests LABEL integration
    SOURCES RealClipTest.cpp
    DEPS puppet::retarget puppet::motion puppet::annotation)
endif()
