puppet_library(image
  SOURCES src/Colour.cpp src/MaskOps.cpp src/Read.cpp src/Page.cpp src/Template.cpp src/Lighting.cpp
          src/Figure.cpp src/Quality.cpp
  PUBLIC_DEPS puppet::base puppet::opencv)
