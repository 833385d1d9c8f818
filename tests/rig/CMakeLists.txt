puppet_test(triangulate_tests LABEL unit
  SOURCES TriangulateTest.cpp
  DEPS puppet::triangulate glm::glm)
puppet_test(rig_tests LABEL unit
  SOURCES RigTest.cpp RigFileTest.cpp RealRigTest.cpp TextureFillTest.cpp
  DEPS puppet::rig puppet::annotation)
# The builder's own helpers (TextureFillTest).
target_include_directories(rig_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/rig/src)
# The shipped command line on a synthetic annotation folder.
if(TARGET puppet AND PUPPET_BUILD_TESTS)
  puppet_test(rig_cli_tests LABEL integration
    SOURCES CliTest.cpp
    DEPS puppet::annotation nlohmann_json::nlohmann_json)
  target_compile_definitions(rig_cli_tests PRIVATE PUPPET_CLI="$<TARGET_FILE:puppet>")
  add_dependencies(rig_cli_tests puppet)
endif()
# Drawing understanding of the real photos, then their rigs (a few seconds per photo).
puppet_test(rig_photo_tests LABEL integration
  SOURCES PhotoRigTest.cpp
  DEPS puppet::rig puppet::annotation puppet::image)
