# Cross toolchain for the arm64 boards (Raspberry Pi 5 and friends), Debian 12.
#   tools/setup --cross   installs g++-aarch64-linux-gnu and qemu-user on the host and unpacks
#                         the arm64 libraries into a sysroot of their own
#                         ($PUPPET_SYSROOT_AARCH64, default /opt/paper-puppet/sysroot-aarch64).
# The sysroot keeps the host's amd64 packages untouched: several arm64 -dev packages (OpenCV's
# imgcodecs and contrib, yaml-cpp, Boost) are not co-installable with their amd64 twins as
# multiarch packages. Test programs run under qemu-aarch64 through CMAKE_CROSSCOMPILING_EMULATOR
# (ctest and gtest_discover_tests honour it), with the sysroot as its library prefix.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

if(DEFINED ENV{PUPPET_SYSROOT_AARCH64})
  set(PUPPET_SYSROOT_AARCH64 $ENV{PUPPET_SYSROOT_AARCH64})
elseif(NOT PUPPET_SYSROOT_AARCH64)
  set(PUPPET_SYSROOT_AARCH64 /opt/paper-puppet/sysroot-aarch64)
endif()
if(NOT EXISTS ${PUPPET_SYSROOT_AARCH64}/usr/include/aarch64-linux-gnu)
  message(FATAL_ERROR "no arm64 sysroot at ${PUPPET_SYSROOT_AARCH64}: run `tools/setup --cross`")
endif()

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_SYSROOT ${PUPPET_SYSROOT_AARCH64})

set(CMAKE_FIND_ROOT_PATH ${PUPPET_SYSROOT_AARCH64})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config must see only the sysroot's arm64 .pc files, and prefix their paths with it.
set(ENV{PKG_CONFIG_DIR} "")
set(ENV{PKG_CONFIG_LIBDIR}
  "${PUPPET_SYSROOT_AARCH64}/usr/lib/aarch64-linux-gnu/pkgconfig:${PUPPET_SYSROOT_AARCH64}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} ${PUPPET_SYSROOT_AARCH64})

find_program(PUPPET_QEMU_AARCH64 qemu-aarch64)
if(PUPPET_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${PUPPET_QEMU_AARCH64} -L ${PUPPET_SYSROOT_AARCH64})
endif()
