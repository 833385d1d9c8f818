# The project's own demo drawing, drawn procedurally at build time (never copied from the data):
# a photo of the page for the whole pipeline and the flat page, in ${PROJECT_BINARY_DIR}/assets,
# installed to share/paper-puppet/. The custom command names the target, so a cross build runs
# it through CMAKE_CROSSCOMPILING_EMULATOR.
find_package(CLI11 REQUIRED)
add_library(puppet_demo_art STATIC Brush.cpp Drawing.cpp)
target_include_directories(puppet_demo_art PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(puppet_demo_art PUBLIC puppet::opencv PRIVATE puppet::warnings)
add_executable(puppet-demo-drawing main.cpp)
target_link_libraries(puppet-demo-drawing PRIVATE puppet::warnings puppet_demo_art CLI11::CLI11)

set(PUPPET_ASSETS_DIR ${PROJECT_BINARY_DIR}/assets)
set(PUPPET_DEMO_PHOTO ${PUPPET_ASSETS_DIR}/demo-drawing.png CACHE INTERNAL "demo drawing photo")
set(PUPPET_DEMO_PAGE ${PUPPET_ASSETS_DIR}/demo-page.png CACHE INTERNAL "demo drawing page")
add_custom_command(
  OUTPUT ${PUPPET_DEMO_PHOTO} ${PUPPET_DEMO_PAGE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PUPPET_ASSETS_DIR}
  COMMAND puppet-demo-drawing -o ${PUPPET_DEMO_PHOTO} --page ${PUPPET_DEMO_PAGE}
  DEPENDS puppet-demo-drawing
  COMMENT "Drawing the demo drawing"
  VERBATIM)
add_custom_target(demo-drawing ALL DEPENDS ${PUPPET_DEMO_PHOTO} ${PUPPET_DEMO_PAGE})
install(FILES ${PUPPET_DEMO_PHOTO} ${PUPPET_DEMO_PAGE} DESTINATION share/paper-puppet COMPONENT assets)
install(TARGETS puppet-demo-drawing RUNTIME DESTINATION bin COMPONENT tools)
