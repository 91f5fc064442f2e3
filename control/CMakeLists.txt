# control: gestures - touch streams, gesture features, the SQLite example database, KNN +
# interpolation, the synthetic designers (the game's demo draws with them). Headless: never
# includes SDL, OpenGL or ImGui.
# control_lab: the offline parts the game never runs - the default (synthetic) database build
# (its reason to depend on content/), the leave-one-designer-out evaluation, the baselines and
# the real-hands evaluation. Tools and tests link it; the game links control only.
set(CONTROL_LAB_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/baselines.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/default_db.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/eval.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/realhands.cpp)
file(GLOB CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM CONTROL_SOURCES ${CONTROL_LAB_SOURCES})
add_library(control STATIC ${CONTROL_SOURCES})
target_include_directories(control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(control SYSTEM PRIVATE /usr/include)
target_link_libraries(control PUBLIC sim PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json PkgConfig::LZ4 Eigen3::Eigen)
# FLANN is used header-only (<flann/flann.hpp>, /usr/include) and needs lz4 at link time.

add_library(control_lab STATIC ${CONTROL_LAB_SOURCES})
target_include_directories(control_lab SYSTEM PRIVATE /usr/include)
target_link_libraries(control_lab PUBLIC control content PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json Eigen3::Eigen)
