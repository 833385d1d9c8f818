# Rendering benchmarks (reported, never asserted): CPU and GPU time of a 1920x1080 frame with 1
# and 8 characters on this machine's GPU (llvmpipe here), and draw calls per character.
if(TARGET puppet_display_headless AND TARGET puppet_render AND TARGET puppet_demo_art
   AND TARGET puppet_rig AND TARGET puppet_scene)
  puppet_benchmark(render_bench
    SOURCES RenderBench.cpp ${PROJECT_SOURCE_DIR}/tests/render/support/DemoCharacter.cpp
    DEPS puppet::display_headless puppet::render puppet::scene puppet::rig puppet::motion
      puppet::annotation puppet_demo_art PkgConfig::EGL PkgConfig::GLESV2)
  target_include_directories(render_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/render/support)
  if(DEFINED PUPPET_CLIP_DIR)
    target_compile_definitions(render_bench PRIVATE PUPPET_CLIP_DIR="${PUPPET_CLIP_DIR}")
  endif()
endif()
