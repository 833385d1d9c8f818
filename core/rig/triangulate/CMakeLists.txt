# The only target that includes CGAL (GPL-3.0-or-later Triangulation_2 / Mesh_2 headers, about
# 20 s and 1 GB to compile): one translation unit behind include/puppet/triangulate/.
puppet_library(triangulate
  SOURCES src/Triangulate.cpp
  PUBLIC_DEPS puppet::base glm::glm
  PRIVATE_DEPS CGAL::CGAL)
# GCC's flow analysis reports possible null dereferences inside CGAL and Boost templates
# instantiated here (not in our code); SYSTEM includes do not silence middle-end warnings.
set_source_files_properties(src/Triangulate.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
