if(TARGET puppet::scene AND TARGET puppet::rig AND TARGET puppet::retarget)
  puppet_test(scene_character_tests LABEL unit
    SOURCES CharacterTest.cpp
    DEPS puppet::scene puppet::rig puppet::retarget puppet::deform puppet::testalloc)
endif()
if(TARGET puppet::scene AND TARGET puppet::rig AND TARGET puppet::annotation AND TARGET puppet::motion)
  puppet_test(scene_character_real_tests LABEL integration
    SOURCES RealCharacterTest.cpp
    DEPS puppet::scene puppet::rig puppet::annotation puppet::motion)
endif()
if(TARGET puppet::scene AND TARGET puppet::rig AND TARGET puppet_render_testsupport AND TARGET puppet_display_headless)
  puppet_test(scene_character_render_tests LABEL render
    SOURCES EnclosureRenderTest.cpp
    DEPS puppet::scene puppet::rig puppet_render_testsupport)
endif()
