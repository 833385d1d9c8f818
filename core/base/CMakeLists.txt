find_package(ZLIB REQUIRED)
puppet_library(base
  SOURCES src/BinaryIO.cpp src/ImageHeader.cpp src/Joints.cpp src/Log.cpp src/Result.cpp
    src/Text.cpp
  PUBLIC_DEPS tl::expected
  PRIVATE_DEPS ZLIB::ZLIB)
