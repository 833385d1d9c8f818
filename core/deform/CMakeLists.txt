# Two-step ARAP (Igarashi et al. 2005; spec 2.9). Eigen stays inside src/Arap.cpp.
puppet_library(deform
  SOURCES src/Arap.cpp
  PUBLIC_DEPS puppet::base glm::glm
  PRIVATE_DEPS Eigen3::Eigen)
