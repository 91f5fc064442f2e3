# crowdctl-boxing-viewer: the interactive boxing skill-graph viewer (SDL2 + OpenGL 3.3 + Dear
# ImGui 1.86), a thin shell over mocap/. Built only with CROWDCTL_BUILD_GAME (a GL dev stack).
find_package(SDL2 REQUIRED CONFIG)
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

file(GLOB BOXING_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(crowdctl-boxing-viewer ${BOXING_VIEWER_SOURCES})
target_include_directories(crowdctl-boxing-viewer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(crowdctl-boxing-viewer PRIVATE GL_GLEXT_PROTOTYPES)
target_link_libraries(crowdctl-boxing-viewer PRIVATE mocap sim SDL2::SDL2 OpenGL::GL PkgConfig::IMGUI
  PkgConfig::STB crowdctl_cli CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})
