# puppet::export: MP4 and GIF (ffmpeg), PNG-sequence writers and the headless movie loop.
if(NOT TARGET puppet_display_headless OR NOT TARGET puppet_render)
  message(STATUS "video export: not built (needs headless EGL and the renderer)")
  return()
endif()
set(sources src/VideoWriter.cpp src/PngSequence.cpp src/Movie.cpp)
if(PUPPET_HAVE_FFMPEG)
  list(APPEND sources src/Libav.cpp src/Mp4.cpp src/Gif.cpp)
else()
  list(APPEND sources src/NoLibav.cpp)
endif()
puppet_library(export
  SOURCES ${sources}
  PUBLIC_DEPS puppet::base puppet::scene puppet::render puppet::display_headless
  PRIVATE_DEPS puppet::opencv)
if(PUPPET_HAVE_FFMPEG)
  target_link_libraries(puppet_export PRIVATE PkgConfig::LIBAV)
  target_compile_definitions(puppet_export PUBLIC PUPPET_HAVE_MP4=1 PUPPET_HAVE_GIF=1)
endif()
