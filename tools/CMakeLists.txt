# tools: command-line programs over the libraries. `crowdctl` has git-style subcommands;
# each subcommand family lives in its own cmd_*.cpp and registers itself (commands.cpp).
# The numeric checks shared by every program's command line (header only).
add_library(crowdctl_cli INTERFACE)
target_include_directories(crowdctl_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(crowdctl_cli INTERFACE CLI11::CLI11)

# What crowdctl's commands and its benchmarks (bench/) share: the real-data directory.
add_library(crowdctl_cli_util STATIC ${CMAKE_CURRENT_SOURCE_DIR}/common/cli_util.cpp)
target_link_libraries(crowdctl_cli_util PUBLIC crowdctl_cli)

# The subcommands (everything but main.cpp) are a library: crowdctl and the option-parsing
# fuzz target (fuzz/fuzz_options_crowdctl.cpp) link the same command line. `crowdctl bench`
# is the library crowdctl_bench (bench/CMakeLists.txt).
file(GLOB CROWDCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/crowdctl/*.cpp)
list(FILTER CROWDCTL_SOURCES EXCLUDE REGEX "/main\\.cpp$")
add_library(crowdctl_commands STATIC ${CROWDCTL_SOURCES})
target_include_directories(crowdctl_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/crowdctl
  PRIVATE ${LEMON_INCLUDE_DIRS})
target_link_libraries(crowdctl_commands PUBLIC crowdctl_bench sim content control_lab control
  mocap_lab mocap crowdctl_cli crowdctl_cli_util CLI11::CLI11 nlohmann_json::nlohmann_json
  PkgConfig::CAIRO Threads::Threads)
add_executable(crowdctl ${CMAKE_CURRENT_SOURCE_DIR}/crowdctl/main.cpp)
target_link_libraries(crowdctl PRIVATE crowdctl_commands)

# Interactive boxing skill-graph viewer (SDL2 + ImGui), a thin shell over mocap/.
if(CROWDCTL_BUILD_GAME AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/boxing_viewer/CMakeLists.txt)
  add_subdirectory(boxing_viewer)
endif()
