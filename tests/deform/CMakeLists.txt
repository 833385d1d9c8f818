puppet_test(deform_tests LABEL unit
  SOURCES ArapTest.cpp
  DEPS puppet::deform glm::glm)
# Counts malloc calls by replacing malloc: incompatible with the sanitizers' allocators.
if(NOT PUPPET_SANITIZE AND NOT PUPPET_FUZZ)
  puppet_test(deform_alloc_tests LABEL unit
    SOURCES ArapAllocTest.cpp
    DEPS puppet::deform glm::glm)
endif()
