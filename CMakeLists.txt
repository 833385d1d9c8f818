cmake_minimum_required(VERSION 3.25)

project(PaperPuppet
  VERSION 0.1.0
  DESCRIPTION "Offline puppet-show kiosk: children's drawings animated with 2.5D character rigs"
  LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(PUPPET_BUILD_TESTS "Build the test programs" ON)
option(PUPPET_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(PUPPET_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(PUPPET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(PuppetCompiler)
include(PuppetDependencies)
include(PuppetTesting)

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(firmware)
add_subdirectory(board)
add_subdirectory(tools)
if(PUPPET_BUILD_TESTS OR PUPPET_BUILD_BENCHMARKS OR PUPPET_FUZZ)
  add_subdirectory(tests)
endif()

include(PuppetPackaging)
puppet_print_summary()
