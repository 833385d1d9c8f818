# Cross toolchain for the arm64 boards (Raspberry Pi 5 and friends), Debian 12 multiarch:
#   tools/setup --cross   installs g++-aarch64-linux-gnu, qemu-user and the :arm64 libraries.
# Test programs run under qemu-aarch64 through CMAKE_CROSSCOMPILING_EMULATOR (ctest and
# gtest_discover_tests honour it). `-L /` matters: with libc6:arm64 installed,
# `-L /usr/aarch64-linux-gnu` hangs qemu (PLATFORM.md).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config must see only the arm64 .pc files.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")

find_program(PUPPET_QEMU_AARCH64 qemu-aarch64)
if(PUPPET_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${PUPPET_QEMU_AARCH64} -L /)
endif()
