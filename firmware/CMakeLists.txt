# The kiosk application: the one place that names concrete drivers.
#   puppet::firmware  the kiosk's logic (board config, state machine, UI, composition root)
#   puppet-kiosk      the program (systemd service on the board, simulated sessions on board/sim)
set(PUPPET_FIRMWARE_SOURCES
  src/BoardConfig.cpp
  src/EventLog.cpp
  src/Pictures.cpp
  src/Script.cpp
  src/Service.cpp
  src/SimClock.cpp
  src/Worker.cpp
)
puppet_library(firmware
  SOURCES ${PUPPET_FIRMWARE_SOURCES}
  PUBLIC_DEPS puppet::base puppet::loop puppet::buttons puppet::storage puppet::display puppet::scene
              puppet::opencv glm::glm Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
if(PUPPET_HAVE_SYSTEMD)
  target_link_libraries(puppet_firmware PRIVATE PkgConfig::LIBSYSTEMD)
  target_compile_definitions(puppet_firmware PRIVATE PUPPET_HAVE_SYSTEMD=1)
endif()
