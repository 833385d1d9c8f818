# Draws scene::DrawList with OpenGL ES 2.0/3.0: the only core code with GL. It needs only a
# current context (the display or the tests provide one); no EGL here.
if(NOT TARGET PkgConfig::GLESV2)
  message(STATUS "core/render: not built (no glesv2)")
  return()
endif()
puppet_library(render
  SOURCES src/Color.cpp src/Renderer.cpp src/Shaders.cpp
  PUBLIC_DEPS puppet::base puppet::scene glm::glm
  PRIVATE_DEPS PkgConfig::GLESV2)
