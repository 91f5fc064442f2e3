# control: gestures - touch streams, gesture features, the SQLite example database, KNN +
# interpolation. Headless: never includes SDL, OpenGL or ImGui.
file(GLOB CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(control STATIC ${CONTROL_SOURCES})
target_include_directories(control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(control SYSTEM PRIVATE /usr/include)
target_link_libraries(control PUBLIC sim content PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json PkgConfig::LZ4 Eigen3::Eigen)
# FLANN is used header-only (<flann/flann.hpp>, /usr/include) and needs lz4 at link time.
