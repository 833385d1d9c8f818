# The 2.5D character rig (paper 3.2, spec 2). CGAL lives only in triangulate/.
add_subdirectory(triangulate)
puppet_library(rig
  SOURCES src/Rig.cpp src/Views.cpp src/Internal.cpp src/Labels.cpp src/Meshing.cpp src/Build.cpp
    src/RigFile.cpp
  PUBLIC_DEPS puppet::base puppet::deform puppet::annotation glm::glm puppet::opencv
  PRIVATE_DEPS puppet::triangulate)
