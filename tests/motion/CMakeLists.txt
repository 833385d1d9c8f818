# Motion: BVH reader, forward kinematics, skeleton mapping, clip builder, clip file, sampling.
puppet_test(motion_tests LABEL unit
  SOURCES BvhParseTest.cpp BvhMalformedTest.cpp ForwardKinematicsTest.cpp MappingTest.cpp
          ClipBuilderTest.cpp ClipFileTest.cpp Synthetic.cpp
  DEPS puppet::motion)
# Replaces operator new to count allocations, so it has a program of its own.
puppet_test(motion_sample_tests LABEL unit SOURCES SampleTest.cpp DEPS puppet::motion puppet::testalloc)
# On the shared real data (skips without it).
puppet_test(motion_data_tests LABEL unit SOURCES RealDataTest.cpp DEPS puppet::motion)
# The clips puppet-clips authors (tools/clips).
if(TARGET puppet::clipauthoring AND PUPPET_BUILD_TESTS)
  puppet_test(authored_clips_tests LABEL unit SOURCES AuthoredClipsTest.cpp DEPS puppet::clipauthoring)
  target_include_directories(authored_clips_tests PRIVATE ${PROJECT_SOURCE_DIR}/tools/clips/src)
  string(REPLACE ";" "," clip_names "${PUPPET_CLIP_NAMES}")
  target_compile_definitions(authored_clips_tests PRIVATE PUPPET_CLIP_NAMES="${clip_names}")
endif()

# The command line on files this repository makes: a humanoid BVH of the fuzz seeds (the rig's
# skeleton, 22 joints, 3 frames) and an authored clip.
if(TARGET puppet AND PUPPET_BUILD_TESTS)
  set(rig_bvh ${PROJECT_SOURCE_DIR}/tests/fuzz/motion/corpus/fuzz_bvh/rig.bvh)
  add_test(NAME motion.cli.info_bvh COMMAND puppet clip info ${rig_bvh} --json)
  set_tests_properties(motion.cli.info_bvh PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "\"joints\":22,\"end_sites\":5,\"channels\":69,\"frames\":3,.*\"convention\":\"mixamo\".*\"left_elbow\":\"LeftForeArm\"")
  add_test(NAME motion.cli.build COMMAND puppet clip build ${rig_bvh} -o ${CMAKE_CURRENT_BINARY_DIR}/rig.clip)
  set_tests_properties(motion.cli.build PROPERTIES LABELS integration FIXTURES_SETUP motion.rig_clip)
  add_test(NAME motion.cli.info_clip COMMAND puppet clip info ${CMAKE_CURRENT_BINARY_DIR}/rig.clip --json)
  set_tests_properties(motion.cli.info_clip PROPERTIES LABELS integration FIXTURES_REQUIRED motion.rig_clip
    PASS_REGULAR_EXPRESSION "\"joints\":22,.*\"frames\":3,.*\"up_axis\":\"Y\"")
  # A built clip holds its mapping: a mapping file is refused, not silently ignored.
  add_test(NAME motion.cli.info_clip_refuses_mapping COMMAND puppet clip info
    ${CMAKE_CURRENT_BINARY_DIR}/rig.clip --mapping ${CMAKE_CURRENT_SOURCE_DIR}/any.map)
  set_tests_properties(motion.cli.info_clip_refuses_mapping PROPERTIES LABELS integration
    FIXTURES_REQUIRED motion.rig_clip PASS_REGULAR_EXPRESSION "--mapping applies to a BVH file")
  add_test(NAME motion.cli.info_authored COMMAND puppet clip info ${PUPPET_CLIP_DIR}/spin.clip --json)
  set_tests_properties(motion.cli.info_authored PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "\"convention\":\"authored\".*\"turn_degrees\":3(59\\.[5-9]|60\\.[0-4])")
  # Bad input: a non-zero exit and one line on stderr.
  add_test(NAME motion.cli.refuses_unmappable COMMAND puppet clip info
    ${PROJECT_SOURCE_DIR}/tests/fuzz/motion/corpus/fuzz_bvh/small.bvh --json)
  set_tests_properties(motion.cli.refuses_unmappable PROPERTIES LABELS integration WILL_FAIL TRUE)
  add_test(NAME motion.cli.refuses_missing COMMAND puppet clip info ${CMAKE_CURRENT_BINARY_DIR}/none.bvh)
  set_tests_properties(motion.cli.refuses_missing PROPERTIES LABELS integration WILL_FAIL TRUE)
endif()
