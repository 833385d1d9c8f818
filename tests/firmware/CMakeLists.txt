# The kiosk: its parts (unit) and whole sessions of the shipped program on the simulated board
# (integration).
if(NOT TARGET puppet_firmware)
  return()
endif()

add_library(puppet_firmware_sessions STATIC support/Session.cpp)
target_include_directories(puppet_firmware_sessions PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(puppet_firmware_sessions PUBLIC puppet::testsupport
  PRIVATE puppet::warnings nlohmann_json::nlohmann_json)
target_compile_definitions(puppet_firmware_sessions PUBLIC
  PUPPET_KIOSK_BIN="$<TARGET_FILE:puppet-kiosk>"
  PUPPET_TEST_ASSETS_DIR="${PROJECT_BINARY_DIR}/assets"
  PUPPET_TEST_SESSIONS_DIR="${PROJECT_BINARY_DIR}/test-sessions")

puppet_test(firmware_tests LABEL unit
  SOURCES BoardConfigTest.cpp FailureStreakTest.cpp LogFileTest.cpp PartsTest.cpp
  DEPS puppet::firmware nlohmann_json::nlohmann_json puppet::testalloc)
# Which display backends the firmware can open in this build (display::builtinBackends).
if(TARGET puppet::display_kms)
  target_compile_definitions(firmware_tests PRIVATE PUPPET_TEST_HAVE_KMS=1)
endif()
if(TARGET puppet::display_headless)
  target_compile_definitions(firmware_tests PRIVATE PUPPET_TEST_HAVE_EGL=1)
endif()

puppet_test(firmware_frame_loop_tests LABEL integration TIMEOUT 600
  SOURCES FrameLoopTest.cpp
  DEPS puppet::firmware puppet::testalloc)
target_compile_definitions(firmware_frame_loop_tests PRIVATE
  PUPPET_TEST_ASSETS_DIR="${PROJECT_BINARY_DIR}/assets")

puppet_test(firmware_session_tests LABEL integration TIMEOUT 900
  SOURCES SessionTest.cpp
  DEPS puppet_firmware_sessions puppet::opencv)
if(PUPPET_HAVE_SYSTEMD)
  target_compile_definitions(firmware_session_tests PRIVATE PUPPET_HAVE_SYSTEMD=1)
endif()
# The sessions run the program and play the generated assets.
add_dependencies(firmware_session_tests puppet-kiosk puppet_kiosk_assets)
add_dependencies(firmware_frame_loop_tests puppet_kiosk_assets)
