puppet_library(annotation
  SOURCES src/Document.cpp src/Validate.cpp src/ImportAd.cpp
  PUBLIC_DEPS puppet::base puppet::opencv glm::glm
  PRIVATE_DEPS puppet::image nlohmann_json::nlohmann_json yaml-cpp)
