# Board configurations are data: installed with the firmware.
install(DIRECTORY sim DESTINATION share/paper-puppet/board COMPONENT firmware
  PATTERN "*.service" EXCLUDE)
