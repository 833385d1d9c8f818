# The gallery of recent characters: atomic, checksummed, bounded, written through an injectable
# file-system interface (POSIX on the board, an in-memory model with power cuts and a full disk
# in tests).
puppet_library(storage
  SOURCES src/FileSystem.cpp src/PosixFileSystem.cpp src/MemoryFileSystem.cpp src/Gallery.cpp
  PUBLIC_DEPS puppet::base tl::expected)
