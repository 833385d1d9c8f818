# `puppet`: one program, one cmd_<name>.cpp per subcommand (each registers itself).
find_package(CLI11 REQUIRED)
file(GLOB PUPPET_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(puppet main.cpp ${PUPPET_CLI_COMMANDS})
target_link_libraries(puppet PRIVATE puppet::warnings puppet::base CLI11::CLI11 nlohmann_json::nlohmann_json)
# Each command's stage library is linked from tools/puppet/Commands.cmake (one line per stage).
include(${CMAKE_CURRENT_SOURCE_DIR}/Commands.cmake)
install(TARGETS puppet RUNTIME DESTINATION bin COMPONENT tools)
