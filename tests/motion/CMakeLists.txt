# Motion: BVH reader, forward kinematics, skeleton mapping, clip builder, clip file, sampling.
puppet_test(motion_tests LABEL unit
  SOURCES BvhParseTest.cpp BvhMalformedTest.cpp ForwardKinematicsTest.cpp MappingTest.cpp
          ClipBuilderTest.cpp ClipFileTest.cpp Synthetic.cpp
  DEPS puppet::motion)
# Replaces operator new to count allocations, so it has a program of its own.
puppet_test(motion_sample_tests LABEL unit SOURCES SampleTest.cpp DEPS puppet::motion)
# On the shared real data (skips without it).
puppet_test(motion_data_tests LABEL unit SOURCES RealDataTest.cpp DEPS puppet::motion)
# The clips puppet-clips authors (tools/clips).
if(TARGET puppet::clipauthoring AND PUPPET_BUILD_TESTS)
  puppet_test(authored_clips_tests LABEL unit SOURCES AuthoredClipsTest.cpp DEPS puppet::clipauthoring)
  target_include_directories(authored_clips_tests PRIVATE ${PROJECT_SOURCE_DIR}/tools/clips/src)
  string(REPLACE ";" "," clip_names "${PUPPET_CLIP_NAMES}")
  target_compile_definitions(authored_clips_tests PRIVATE PUPPET_CLIP_NAMES="${clip_names}")
endif()
