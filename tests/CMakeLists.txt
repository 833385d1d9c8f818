# Unit, golden, render, integration and hw tests (CTest labels), fuzz targets and benchmarks.
add_library(puppet_testsupport STATIC support/ScratchDir.cpp support/TestData.cpp)
add_library(puppet::testsupport ALIAS puppet_testsupport)
target_include_directories(puppet_testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/include)
target_link_libraries(puppet_testsupport PUBLIC puppet::base PRIVATE puppet::warnings)
target_compile_definitions(puppet_testsupport PRIVATE
  PUPPET_BUILD_DEFAULT_DATA_DIR="${PUPPET_DEFAULT_DATA_DIR}"
  PUPPET_BUILD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The allocation counter (replaces operator new in the programs that link it).
add_library(puppet_testalloc OBJECT support/Allocations.cpp)
add_library(puppet::testalloc ALIAS puppet_testalloc)
target_include_directories(puppet_testalloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/include)
target_link_libraries(puppet_testalloc PRIVATE puppet::warnings)

file(GLOB children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT children)
foreach(child IN LISTS children)
  if(child STREQUAL "support" OR (child STREQUAL "bench" AND NOT PUPPET_BUILD_BENCHMARKS))
    continue()
  endif()
  # Without the test programs only the benchmarks and fuzz targets are configured (the test
  # folders set properties on their test targets).
  if(NOT PUPPET_BUILD_TESTS AND NOT child STREQUAL "bench" AND NOT child STREQUAL "fuzz")
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt)
    add_subdirectory(${child})
  endif()
endforeach()
