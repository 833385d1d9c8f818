# puppet-clips: authors the motion clips the kiosk ships and writes them into the firmware's
# assets at build time (${PROJECT_BINARY_DIR}/assets/clips, installed to share/paper-puppet/clips).
puppet_library(clipauthoring
  SOURCES src/Rig.cpp src/Catalogue.cpp
  PUBLIC_DEPS puppet::motion)

find_package(CLI11 REQUIRED)
add_executable(puppet-clips src/main.cpp)
target_link_libraries(puppet-clips PRIVATE puppet::clipauthoring puppet::warnings CLI11::CLI11)
install(TARGETS puppet-clips RUNTIME DESTINATION bin COMPONENT tools)

# The catalogue's clips, in its order (puppet-clips --expect fails the build when they differ).
set(PUPPET_CLIP_NAMES walk run wave jump dance spin turnaround circle_walk cartwheel
    jumping_jacks skip march idle CACHE INTERNAL "Clips authored by puppet-clips")
set(PUPPET_CLIP_DIR ${PROJECT_BINARY_DIR}/assets/clips CACHE INTERNAL "Authored clip assets")
set(clip_files "")
foreach(clip IN LISTS PUPPET_CLIP_NAMES)
  list(APPEND clip_files ${PUPPET_CLIP_DIR}/${clip}.clip)
endforeach()
# COMMAND names the target, so a cross build runs it through CMAKE_CROSSCOMPILING_EMULATOR.
add_custom_command(OUTPUT ${clip_files}
  COMMAND puppet-clips --out ${PUPPET_CLIP_DIR} --expect ${PUPPET_CLIP_NAMES}
  DEPENDS puppet-clips
  COMMENT "Authoring the motion clips into ${PUPPET_CLIP_DIR}"
  VERBATIM)
add_custom_target(puppet_clip_assets ALL DEPENDS ${clip_files})
install(FILES ${clip_files} DESTINATION share/paper-puppet/clips COMPONENT runtime)
