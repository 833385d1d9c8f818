puppet_library(annotation
  SOURCES src/Document.cpp src/Validate.cpp src/ImportAd.cpp src/Skeleton.cpp src/Cues.cpp
          src/Understand.cpp src/Edit.cpp
  PUBLIC_DEPS puppet::base puppet::image puppet::opencv glm::glm
  PRIVATE_DEPS nlohmann_json::nlohmann_json yaml-cpp)
