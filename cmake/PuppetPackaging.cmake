# Debian packages through CPack: `cpack --config CPackConfig.cmake` (or `cmake --build . --target
# package`) in a build folder configured with -DCMAKE_INSTALL_PREFIX=/usr (the release and
# cross-aarch64 presets do so). Two packages, named after their component groups:
#   puppet-kiosk  the kiosk: bin/puppet-kiosk, its assets (clips, the demo drawing and its rig),
#                 the board configs, the systemd unit and the udev rules; postinst creates the
#                 service's user `paper-puppet` (board/debian/).
#   puppet-tools  the command-line programs (puppet, puppet-clips, puppet-demo-drawing,
#                 puppet-template).
# The architecture is the target's (arm64 in a cross build, amd64 natively). Dependencies come
# from dpkg-shlibdeps; in a cross build it reads the arm64 sysroot's shlibs and symbols (kept
# by `tools/setup --cross` in <sysroot>/DEBIAN/) and the cross objdump.
include(GNUInstallDirs)

# The board whose unit the package installs as paper-puppet.service (every board config is
# installed; /etc/default/paper-puppet may point the service at another one).
set(PUPPET_PACKAGE_BOARD "" CACHE STRING
  "Board whose systemd unit the package installs (default: rpi5 on aarch64, x86-kiosk otherwise)")
if(PUPPET_PACKAGE_BOARD STREQUAL "")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
    set(puppet_board rpi5)
  else()
    set(puppet_board x86-kiosk)
  endif()
else()
  set(puppet_board ${PUPPET_PACKAGE_BOARD})
endif()
set(puppet_board_dir ${PROJECT_SOURCE_DIR}/board)
if(NOT EXISTS ${puppet_board_dir}/${puppet_board}/paper-puppet.service)
  message(FATAL_ERROR "PUPPET_PACKAGE_BOARD=${puppet_board}: no board/${puppet_board}/paper-puppet.service")
endif()
if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  message(STATUS "Packaging: CMAKE_INSTALL_PREFIX is ${CMAKE_INSTALL_PREFIX}; Debian packages want /usr")
endif()

# Board configs: data the firmware reads from <prefix>/share/paper-puppet/board/<name>/.
foreach(board rpi5 x86-kiosk)
  if(EXISTS ${puppet_board_dir}/${board}/board.json)
    install(FILES ${puppet_board_dir}/${board}/board.json
      DESTINATION ${CMAKE_INSTALL_DATADIR}/paper-puppet/board/${board} COMPONENT firmware)
  endif()
endforeach()

# The unit and the udev rules name /usr paths; another prefix is written into the copy.
file(READ ${puppet_board_dir}/${puppet_board}/paper-puppet.service puppet_unit)
if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  string(REPLACE "/usr/" "${CMAKE_INSTALL_PREFIX}/" puppet_unit "${puppet_unit}")
endif()
file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/packaging/paper-puppet.service CONTENT "${puppet_unit}")
set_property(DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${puppet_board_dir}/${puppet_board}/paper-puppet.service)
install(FILES ${PROJECT_BINARY_DIR}/packaging/paper-puppet.service
  DESTINATION lib/systemd/system COMPONENT system)
install(FILES ${puppet_board_dir}/rpi5/60-paper-puppet.rules
  DESTINATION lib/udev/rules.d COMPONENT system)
# The board's own guide (the unit's Documentation=), and its boot config where it has one.
install(FILES ${puppet_board_dir}/${puppet_board}/README.md
  DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/puppet-kiosk COMPONENT system)
# The Pi's guide holds what every board shares (staff mode, pictures, logs, the sandbox,
# upgrades): the other boards' guides refer to it by this name.
if(NOT puppet_board STREQUAL "rpi5")
  install(FILES ${puppet_board_dir}/rpi5/README.md RENAME kiosk-guide.md
    DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/puppet-kiosk COMPONENT system)
endif()
if(EXISTS ${puppet_board_dir}/${puppet_board}/config.txt)
  install(FILES ${puppet_board_dir}/${puppet_board}/config.txt
    DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/puppet-kiosk COMPONENT system)
endif()
install(FILES ${puppet_board_dir}/debian/copyright
  DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/puppet-kiosk COMPONENT system)
install(FILES ${puppet_board_dir}/debian/copyright
  DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/puppet-tools COMPONENT tools)

# --- CPack -------------------------------------------------------------------------------------
set(CPACK_PACKAGE_NAME "paper-puppet")
set(CPACK_PACKAGE_VENDOR "Paper Puppet")
set(CPACK_PACKAGE_CONTACT "Paper Puppet maintainers <maintainers@paper-puppet.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_RESOURCE_FILE_LICENSE "${PROJECT_SOURCE_DIR}/LICENSE")
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/packages)

set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_GROUPING ONE_PER_GROUP)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(PUPPET_PACKAGE_RELEASE 1 CACHE STRING "Debian revision of the packages (the part after the -)")
set(CPACK_DEBIAN_PACKAGE_RELEASE ${PUPPET_PACKAGE_RELEASE})
set(CPACK_DEBIAN_PACKAGE_SECTION "misc")
set(CPACK_DEBIAN_PACKAGE_PRIORITY "optional")
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://paper-puppet.invalid/")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

if(CMAKE_CROSSCOMPILING)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
    set(puppet_deb_arch arm64)
  elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|amd64)$")
    set(puppet_deb_arch amd64)
  else()
    set(puppet_deb_arch ${CMAKE_SYSTEM_PROCESSOR})
  endif()
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${puppet_deb_arch})
  # dpkg-shlibdeps finds the target's libraries under -l<dir>, reads their shlibs/symbols from
  # <sysroot>/DEBIAN/ (a "package being built" to dpkg) and calls <triplet>-objdump when
  # DEB_HOST_ARCH names the target.
  if(CMAKE_SYSROOT AND EXISTS ${CMAKE_SYSROOT}/DEBIAN/shlibs)
    set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS
      ${CMAKE_SYSROOT}/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} ${CMAKE_SYSROOT}/lib/${CMAKE_LIBRARY_ARCHITECTURE})
    file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/packaging/CPackProjectConfig.cmake
      CONTENT "set(ENV{DEB_HOST_ARCH} \"${puppet_deb_arch}\")\n")
    set(CPACK_PROJECT_CONFIG_FILE ${PROJECT_BINARY_DIR}/packaging/CPackProjectConfig.cmake)
  else()
    message(STATUS "Packaging: no ${CMAKE_SYSROOT}/DEBIAN/shlibs (run tools/setup --cross): "
      "the packages will list no library dependencies")
    set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
  endif()
endif()

# Component groups -> packages.
set(CPACK_COMPONENTS_ALL firmware runtime assets system tools)
set(CPACK_DEBIAN_KIOSK_PACKAGE_NAME puppet-kiosk)
set(CPACK_DEBIAN_KIOSK_DESCRIPTION
  "Paper Puppet kiosk: children's drawings animated with 2.5D character rigs
 The offline puppet-show kiosk: a child's drawing is photographed, understood, rigged and
 animated with 3D motion on the stage. This package holds the firmware (puppet-kiosk), its
 motion clips and demo drawing, the board configurations (Raspberry Pi 5, x86-64 mini PC),
 the hardened systemd unit paper-puppet.service (board ${puppet_board}) and udev rules.")
# The OpenGL drivers are loaded at run time, so dpkg-shlibdeps cannot see them.
set(CPACK_DEBIAN_KIOSK_PACKAGE_DEPENDS "adduser, init-system-helpers, libegl-mesa0, libgl1-mesa-dri")
set(CPACK_DEBIAN_KIOSK_PACKAGE_CONTROL_EXTRA
  ${puppet_board_dir}/debian/postinst ${puppet_board_dir}/debian/prerm ${puppet_board_dir}/debian/postrm)
set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME puppet-tools)
set(CPACK_DEBIAN_TOOLS_DESCRIPTION
  "Paper Puppet command-line tools
 puppet (annotate, rig, clip, retarget, render drawings into animations), puppet-clips
 (authors the motion clips), puppet-demo-drawing and puppet-template (the drawing template).")

include(CPack)
cpack_add_component_group(kiosk DISPLAY_NAME "Paper Puppet kiosk")
cpack_add_component_group(tools DISPLAY_NAME "Paper Puppet tools")
cpack_add_component(firmware GROUP kiosk DISPLAY_NAME "puppet-kiosk and the board configs")
cpack_add_component(runtime GROUP kiosk DISPLAY_NAME "motion clips")
cpack_add_component(assets GROUP kiosk DISPLAY_NAME "demo drawing and its rig")
cpack_add_component(system GROUP kiosk DISPLAY_NAME "systemd unit, udev rules, documentation")
cpack_add_component(tools GROUP tools DISPLAY_NAME "command-line tools")
