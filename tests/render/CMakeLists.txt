# Rendering tests: scene contracts (unit), the renderer on Mesa's software renderer (render),
# golden images (golden). GL tests skip when the machine has no headless EGL.

if(TARGET puppet_scene)
  puppet_test(scene_stage_tests LABEL unit
    SOURCES DrawListTest.cpp CameraTest.cpp StageTest.cpp
    DEPS puppet::scene puppet::testalloc)
endif()

if(TARGET puppet_render)
  puppet_test(render_color_tests LABEL unit
    SOURCES ColorTest.cpp
    DEPS puppet::render)
endif()

if(TARGET puppet_render AND TARGET puppet_display_headless)
  add_library(puppet_render_testsupport STATIC support/RenderHarness.cpp)
  target_include_directories(puppet_render_testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(puppet_render_testsupport PUBLIC puppet::render puppet::display_headless
    puppet::opencv puppet::testsupport GTest::gtest)
  puppet_test(render_tests LABEL render
    SOURCES RendererTest.cpp
    DEPS puppet_render_testsupport puppet::testalloc PkgConfig::GLESV2)
endif()

if(TARGET puppet_export)
  set(export_deps puppet::export puppet::opencv)
  if(PUPPET_HAVE_FFMPEG)
    list(APPEND export_deps PkgConfig::LIBAV)
  endif()
  puppet_test(export_tests LABEL unit
    SOURCES ExportTest.cpp
    DEPS ${export_deps})
endif()

if(TARGET puppet_demo_art)
  puppet_test(demo_drawing_tests LABEL unit
    SOURCES DemoDrawingTest.cpp
    DEPS puppet_demo_art)
endif()

if(TARGET puppet_render AND TARGET puppet_display_headless AND TARGET puppet_demo_art
   AND TARGET puppet_rig AND TARGET puppet_scene)
  add_library(puppet_render_demo_character STATIC support/DemoCharacter.cpp)
  target_include_directories(puppet_render_demo_character PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(puppet_render_demo_character PUBLIC puppet::rig puppet::scene puppet::motion
    puppet::annotation PRIVATE puppet_demo_art puppet::warnings)
  puppet_test(render_golden_tests LABEL golden
    SOURCES GoldenTest.cpp
    DEPS puppet_render_testsupport puppet_render_demo_character)
endif()

if(TARGET puppet_render_demo_character AND TARGET puppet AND TARGET puppet_export)
  puppet_test(render_cli_tests LABEL integration
    SOURCES RenderCliTest.cpp
    DEPS puppet_render_demo_character puppet::opencv puppet::export)
  target_compile_definitions(render_cli_tests PRIVATE PUPPET_CLI="$<TARGET_FILE:puppet>")
  add_dependencies(render_cli_tests puppet)
endif()
