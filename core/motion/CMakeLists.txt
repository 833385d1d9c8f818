# Motion: BVH import, skeleton mapping, the clip builder (offline) and clip sampling (runtime).
puppet_library(motion
  SOURCES src/Bvh.cpp src/Mapping.cpp src/Topology.cpp src/ClipBuilder.cpp src/ClipFile.cpp
          src/LoadMotion.cpp src/Sample.cpp
  PUBLIC_DEPS puppet::base glm::glm)
