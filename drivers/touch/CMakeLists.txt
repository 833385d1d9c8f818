# The touchscreen: protocol B state machine, calibration, gestures, the evdev reader (raw
# input_event records from a device node or the fake's pipe), libevdev for device descriptions.
set(sources src/MultiTouch.cpp src/TouchCalibration.cpp src/Gestures.cpp src/EvdevTouch.cpp
            src/FakeTouchDevice.cpp)
if(PUPPET_HAVE_EVDEV)
  list(APPEND sources src/EvdevOpener.cpp)
endif()
puppet_library(touch SOURCES ${sources} PUBLIC_DEPS puppet::loop)
if(PUPPET_HAVE_EVDEV)
  target_link_libraries(puppet_touch PRIVATE PkgConfig::LIBEVDEV)
  target_compile_definitions(puppet_touch PUBLIC PUPPET_HAVE_EVDEV=1)
endif()
