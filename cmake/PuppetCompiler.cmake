# Compiler settings that only the project's own targets take (through puppet::warnings).

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_library(puppet_warnings INTERFACE)
add_library(puppet::warnings ALIAS puppet_warnings)
target_compile_options(puppet_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Woverloaded-virtual -Wnull-dereference -Wformat=2
  -Wimplicit-fallthrough)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(puppet_warnings INTERFACE -Wduplicated-cond -Wlogical-op)
  if(CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12's middle-end warnings misfire at -O3 inside libstdc++ itself (`"literal" +
    # std::string&&`, vector::insert of a few bytes: GCC bugs 105651, 106199, 107852): they
    # stay warnings there, never errors, so the ci preset's -Werror judges our code only.
    target_compile_options(puppet_warnings INTERFACE -Wno-error=restrict -Wno-error=array-bounds
                                                     -Wno-error=stringop-overflow
                                                     -Wno-error=stringop-overread)
  endif()
endif()

if(PUPPET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(PUPPET_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PUPPET_FUZZ needs clang (use the 'fuzz' preset)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# puppet_library(<name> [HEAVY] SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One library per core stage or driver: a public include/ folder and an ALIAS puppet::<name>.
function(puppet_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(puppet_${name} STATIC ${ARG_SOURCES})
  add_library(puppet::${name} ALIAS puppet_${name})
  target_include_directories(puppet_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(puppet_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE puppet::warnings ${ARG_PRIVATE_DEPS})
  set_target_properties(puppet_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
