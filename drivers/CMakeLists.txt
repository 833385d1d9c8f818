# One interface per device kind, the real backends (built when their library is found) and the
# fakes the tests use.
foreach(kind loop camera buttons touch display storage)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/CMakeLists.txt)
    add_subdirectory(${kind})
  endif()
endforeach()
