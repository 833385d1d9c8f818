if(TARGET puppet::scene AND TARGET puppet::rig AND TARGET puppet::retarget)
  puppet_test(scene_character_tests LABEL unit
    SOURCES CharacterTest.cpp
    DEPS puppet::scene puppet::rig puppet::retarget puppet::deform)
endif()
