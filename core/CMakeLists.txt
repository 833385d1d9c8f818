# The whole pipeline as libraries, one per stage, with no device, OS-service or window-system
# code. Only render/ touches OpenGL ES, and it only needs a current context.
add_subdirectory(base)
foreach(stage image annotation motion deform rig retarget scene render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
