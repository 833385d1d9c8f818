# Characters on a stage -> draw lists. Sources: every src/*.cpp (two teams add files here).
file(GLOB PUPPET_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT PUPPET_SCENE_SOURCES)
  return()
endif()
puppet_library(scene
  SOURCES ${PUPPET_SCENE_SOURCES}
  PUBLIC_DEPS puppet::base glm::glm)
foreach(dep retarget rig deform motion)
  if(TARGET puppet_${dep} OR EXISTS ${PROJECT_SOURCE_DIR}/core/${dep}/CMakeLists.txt)
    target_link_libraries(puppet_scene PUBLIC puppet::${dep})
  endif()
endforeach()
