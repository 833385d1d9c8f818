# Host programs for people: the `puppet` command line and the authoring tools.
foreach(tool puppet clips demo template)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/CMakeLists.txt)
    add_subdirectory(${tool})
  endif()
endforeach()
