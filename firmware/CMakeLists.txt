# The kiosk application: the one place that names concrete drivers.
file(GLOB PUPPET_FIRMWARE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(PUPPET_FIRMWARE_SOURCES)
  include(${CMAKE_CURRENT_SOURCE_DIR}/Firmware.cmake OPTIONAL)
endif()
