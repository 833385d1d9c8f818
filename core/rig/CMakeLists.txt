# The 2.5D character rig (paper 3.2, spec 2). CGAL lives only in triangulate/.
add_subdirectory(triangulate)
puppet_library(rig
  SOURCES src/Rig.cpp
  PUBLIC_DEPS puppet::base puppet::deform glm::glm puppet::opencv
  PRIVATE_DEPS puppet::triangulate)
if(TARGET puppet::annotation)
  target_link_libraries(puppet_rig PUBLIC puppet::annotation)
else()
  # Until the annotation stage has a library: its contract header only.
  target_include_directories(puppet_rig PUBLIC ${PROJECT_SOURCE_DIR}/core/annotation/include)
endif()
