# Libraries the subcommands use; a stage adds its own line when its cmd_*.cpp appears.
foreach(lib motion image annotation rig deform retarget scene render display_headless export)
  if(TARGET puppet::${lib})
    target_link_libraries(puppet PRIVATE puppet::${lib})
  endif()
endforeach()
