# game: the SDL2 + OpenGL + Dear ImGui application (crowdctl-game). A thin shell over
# control/ and sim/: window, input (touch + mouse emulation), recording/replay, rendering,
# panels, designer mode, headless screenshots and the benchmark. See docs/game.md.
find_package(SDL2 REQUIRED CONFIG)
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED)
find_package(glm CONFIG REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

file(GLOB GAME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(crowdctl-game ${GAME_SOURCES})
target_include_directories(crowdctl-game PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(crowdctl-game PRIVATE GL_GLEXT_PROTOTYPES)
# The benchmark's JSON record names the commit of this source tree (game/headless.cpp).
set_property(SOURCE headless.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  CROWDCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(crowdctl-game PRIVATE sim content control SDL2::SDL2 OpenGL::GL
  PkgConfig::IMGUI PkgConfig::STB glm::glm crowdctl_cli CLI11::CLI11 nlohmann_json::nlohmann_json
  Threads::Threads ${CMAKE_DL_LIBS})
