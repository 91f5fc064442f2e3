# mocap: the motion-analysis library used by tools/ - BVH and two-person text loaders,
# forward kinematics, boxing skill graphs, interaction meshes and EMD retrieval.
# Headless: never includes SDL, OpenGL or ImGui. CGAL stays in one translation unit.
file(GLOB MOCAP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mocap STATIC ${MOCAP_SOURCES})
target_include_directories(mocap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(mocap PRIVATE ${LEMON_INCLUDE_DIRS})
target_link_libraries(mocap PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json PkgConfig::CAIRO ${LEMON_LIBRARIES} Threads::Threads)
