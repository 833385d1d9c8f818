# Device drivers on fakes (unit) and on the real devices (hw: exit 77 when the device is absent).
puppet_test(loop_tests LABEL unit
  SOURCES EventLoopTest.cpp
  DEPS puppet::loop)
puppet_test(storage_tests LABEL unit
  SOURCES GalleryTest.cpp
  DEPS puppet::storage puppet::opencv)
puppet_test(buttons_tests LABEL unit
  SOURCES ButtonsTest.cpp
  DEPS puppet::buttons)
puppet_test(touch_tests LABEL unit
  SOURCES TouchTest.cpp
  DEPS puppet::touch puppet::display)
set(camera_test_sources CameraDecodeTest.cpp FakeCameraTest.cpp)
if(PUPPET_HAVE_V4L2)
  list(APPEND camera_test_sources V4l2CameraTest.cpp)
endif()
puppet_test(camera_tests LABEL unit
  SOURCES ${camera_test_sources}
  DEPS puppet::camera)
puppet_test(devices_hw_tests LABEL hw
  SOURCES HwDevicesTest.cpp
  DEPS puppet::camera puppet::buttons puppet::touch
  TIMEOUT 120)
puppet_test(devices_alloc_tests LABEL unit
  SOURCES SteadyStateAllocTest.cpp
  DEPS puppet::camera puppet::touch puppet::testalloc)
