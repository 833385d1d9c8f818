# The kiosk application: the one place that names concrete drivers.
#   puppet::firmware  the kiosk's logic (board config, state machine, screens, composition root)
#   puppet-kiosk      the program (a systemd service on the board, simulated sessions on board/sim)
foreach(dep render scene rig annotation camera touch)
  if(NOT TARGET puppet::${dep})
    message(STATUS "firmware: not built (puppet::${dep} is missing)")
    return()
  endif()
endforeach()

find_package(ZLIB REQUIRED)
puppet_library(firmware
  SOURCES
    src/BoardConfig.cpp
    src/Characters.cpp
    src/Check.cpp
    src/Devices.cpp
    src/EventLog.cpp
    src/FailureStreak.cpp
    src/Kiosk.cpp
    src/Painter.cpp
    src/Pictures.cpp
    src/Recorder.cpp
    src/Screens.cpp
    src/Script.cpp
    src/Service.cpp
    src/SimClock.cpp
    src/Staff.cpp
    src/Worker.cpp
  PUBLIC_DEPS puppet::base puppet::loop puppet::buttons puppet::camera puppet::touch
              puppet::storage puppet::display puppet::scene puppet::render puppet::rig
              puppet::annotation puppet::image puppet::motion puppet::retarget
              puppet::opencv glm::glm Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json ZLIB::ZLIB)
target_compile_definitions(puppet_firmware PRIVATE PUPPET_FIRMWARE_VERSION="${PROJECT_VERSION}")
# Every display backend this build has (KMS, headless EGL), behind display::builtinBackends().
target_link_libraries(puppet_firmware PRIVATE puppet::display_all)
if(PUPPET_HAVE_SYSTEMD)
  target_link_libraries(puppet_firmware PRIVATE PkgConfig::LIBSYSTEMD)
  target_compile_definitions(puppet_firmware PRIVATE PUPPET_HAVE_SYSTEMD=1)
endif()

find_package(CLI11 REQUIRED)
add_executable(puppet-kiosk src/main.cpp)
target_link_libraries(puppet-kiosk PRIVATE puppet::firmware puppet::warnings CLI11::CLI11)
target_compile_definitions(puppet-kiosk PRIVATE
  PUPPET_FIRMWARE_VERSION="${PROJECT_VERSION}"
  PUPPET_BUILD_ASSETS_DIR="${PROJECT_BINARY_DIR}/assets"
  PUPPET_INSTALL_PREFIX="${CMAKE_INSTALL_PREFIX}")
# The clips and the demo drawing the kiosk plays are generated at build time by tools/, which
# is configured after this folder: the dependency is added once every folder is read.
function(puppet_kiosk_asset_dependencies)
  foreach(assets puppet_clip_assets demo-drawing)
    if(TARGET ${assets})
      add_dependencies(puppet-kiosk ${assets})
    endif()
  endforeach()
  if(TARGET demo-drawing)
    add_dependencies(puppet_kiosk_assets demo-drawing)
  endif()
endfunction()
install(TARGETS puppet-kiosk RUNTIME DESTINATION bin COMPONENT firmware)

# The demo drawing, understood and rigged once at build time, so the attract loop starts with a
# character at once (the kiosk falls back to rigging demo-page.png itself when it is missing).
set(PUPPET_DEMO_RIG ${PROJECT_BINARY_DIR}/assets/demo.rig)
add_custom_command(OUTPUT ${PUPPET_DEMO_RIG}
  COMMAND puppet-kiosk --bake-demo ${PROJECT_BINARY_DIR}/assets/demo-page.png ${PUPPET_DEMO_RIG}
  DEPENDS puppet-kiosk ${PROJECT_BINARY_DIR}/assets/demo-page.png
  COMMENT "Rigging the demo drawing for the attract loop"
  VERBATIM)
add_custom_target(puppet_kiosk_assets ALL DEPENDS ${PUPPET_DEMO_RIG})
install(FILES ${PUPPET_DEMO_RIG} DESTINATION share/paper-puppet COMPONENT assets OPTIONAL)
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL puppet_kiosk_asset_dependencies)
