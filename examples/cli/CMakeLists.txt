find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

# The `imujoint` command. Every command_*.cpp here adds one subcommand
# (declared in commands.hpp, registered in main.cpp).
file(GLOB imujoint_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(imujoint-cli ${imujoint_cli_sources})
set_target_properties(imujoint-cli PROPERTIES OUTPUT_NAME imujoint)
target_link_libraries(imujoint-cli PRIVATE imujoint::imujoint CLI11::CLI11 nlohmann_json::nlohmann_json)
imujoint_strict_warnings(imujoint-cli)
# OPTIONAL: `cmake --install` of a configured tree that was never built installs the headers and
# the package files alone (the command only once it was built).
install(TARGETS imujoint-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} OPTIONAL)
