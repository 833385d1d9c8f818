# Test tiers are CTest labels: unit, golden, render, integration, hw (and fuzz for short fuzz runs).
# A GoogleTest GTEST_SKIP (missing test data, no EGL) reads as "Skipped", never as "Passed";
# hw tests exit 77 when their device is absent.

if(PUPPET_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

set(PUPPET_DEFAULT_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
  "Test data folder used when PUPPET_DATA_DIR is not set")

# puppet_test(<name> LABEL <tier> SOURCES ... [DEPS ...] [TIMEOUT s])
# One GoogleTest program; each TEST becomes one CTest test carrying the tier label.
function(puppet_test name)
  if(NOT PUPPET_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "SOURCES;DEPS" ${ARGN})
  if(NOT ARG_LABEL)
    message(FATAL_ERROR "puppet_test(${name}): LABEL is required (unit, golden, render, integration, hw)")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} puppet::testsupport GTest::gtest GTest::gmock GTest::gtest_main puppet::warnings)
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 120
    PROPERTIES
      LABELS ${ARG_LABEL}
      TIMEOUT ${ARG_TIMEOUT}
      SKIP_RETURN_CODE 77
      SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
      ENVIRONMENT "PUPPET_DEFAULT_DATA_DIR=${PUPPET_DEFAULT_DATA_DIR};PUPPET_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# puppet_benchmark(<name> SOURCES ... [DEPS ...]): a Google Benchmark program, built, never run by CI.
function(puppet_benchmark name)
  if(NOT PUPPET_BUILD_BENCHMARKS)
    return()
  endif()
  find_package(benchmark REQUIRED)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} puppet::testsupport benchmark::benchmark benchmark::benchmark_main puppet::warnings)
  target_compile_definitions(${name} PRIVATE PUPPET_DEFAULT_DATA_DIR="${PUPPET_DEFAULT_DATA_DIR}")
endfunction()

# puppet_fuzzer(<name> SOURCES ... [DEPS ...]): a libFuzzer target, plus a short CTest run of it
# (label fuzz) over its seed corpus folder tests/fuzz/corpus/<name> when present.
function(puppet_fuzzer name)
  if(NOT PUPPET_FUZZ)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} puppet::warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus-${name})
  add_test(NAME ${name}.run
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
      $<TARGET_FILE:${name}> -max_total_time=20 -rss_limit_mb=1024 -timeout=10 ${work} ${corpus})
  set_tests_properties(${name}.run PROPERTIES LABELS fuzz TIMEOUT 120
    FIXTURES_REQUIRED ${name}.corpus)
  add_test(NAME ${name}.corpus COMMAND ${CMAKE_COMMAND} -E make_directory ${work})
  set_tests_properties(${name}.corpus PROPERTIES FIXTURES_SETUP ${name}.corpus LABELS fuzz)
endfunction()
