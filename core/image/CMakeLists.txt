puppet_library(image
  SOURCES src/MaskOps.cpp
  PUBLIC_DEPS puppet::base puppet::opencv)
