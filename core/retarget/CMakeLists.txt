# View-dependent retargeting (paper 3.3, spec 3-4): skeleton pose + camera -> 2D pose of a figure.
set(PUPPET_RETARGET_SOURCES src/Figure.cpp src/ProjectionPlane.cpp src/Retarget.cpp
  src/ViewAngle.cpp)
# Clip playback needs motion::sample(); it joins once the motion library exists.
if(TARGET puppet::motion)
  list(APPEND PUPPET_RETARGET_SOURCES src/ClipSampling.cpp)
endif()
puppet_library(retarget
  SOURCES ${PUPPET_RETARGET_SOURCES}
  PUBLIC_DEPS puppet::base glm::glm)
if(TARGET puppet::motion)
  target_link_libraries(puppet_retarget PUBLIC puppet::motion)
else()
  # Clip.hpp alone (types only) until the motion library lands.
  target_include_directories(puppet_retarget PUBLIC ${PROJECT_SOURCE_DIR}/core/motion/include)
endif()
