# sim: crowds - GMM crowd-motion representation, EM fitting, agents, avoidance, obstacles.
# Headless: never includes SDL, OpenGL or ImGui.
file(GLOB SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sim STATIC ${SIM_SOURCES})
target_include_directories(sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(sim PRIVATE ${LEMON_INCLUDE_DIRS})
target_link_libraries(sim PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json ${LEMON_LIBRARIES})
