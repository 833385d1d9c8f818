# Display tests: rotation, the fallback chain, null, the KMS logic on a fake device (unit); the
# prepared atomic flip (unit, where libdrm is); the headless EGL display (render); the real KMS
# display on the board (hw, skipped here).
puppet_test(display_tests LABEL unit
  SOURCES DisplayTest.cpp KmsTest.cpp
  DEPS puppet::display)
if(TARGET puppet_display_headless)
  puppet_test(display_headless_tests LABEL render
    SOURCES HeadlessDisplayTest.cpp
    DEPS puppet::display_all puppet::display_headless PkgConfig::GLESV2)
endif()
if(TARGET puppet_display_kms)
  puppet_test(display_kms_tests LABEL unit
    SOURCES KmsAtomicFlipTest.cpp
    DEPS PkgConfig::LIBDRM)
  target_include_directories(display_kms_tests PRIVATE ${PROJECT_SOURCE_DIR}/drivers/display/kms/src)
  puppet_test(display_kms_hw_tests LABEL hw
    SOURCES KmsHardwareTest.cpp
    DEPS puppet::display_kms PkgConfig::GLESV2)
endif()
