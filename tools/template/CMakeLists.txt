# `puppet-template`: prints the optional drawing template (ArUco corner markers) as PNG or PDF.
find_package(CLI11 REQUIRED)
add_executable(puppet-template main.cpp)
target_link_libraries(puppet-template PRIVATE puppet::warnings puppet::image CLI11::CLI11)
install(TARGETS puppet-template RUNTIME DESTINATION bin COMPONENT tools)
