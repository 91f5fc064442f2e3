# sim: crowds - GMM crowd-motion representation, EM fitting, agents, avoidance, obstacles.
# Headless: never includes SDL, OpenGL or ImGui.
file(GLOB SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sim STATIC ${SIM_SOURCES})
target_include_directories(sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(sim PRIVATE ${LEMON_INCLUDE_DIRS})
target_link_libraries(sim PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json ${LEMON_LIBRARIES})
# The simulator's inner loops (ORCA half-planes, neighbour search) are written branch-free for
# the vectoriser; it may only if-convert and vectorise sqrt/division when they cannot set errno
# or trap. Nothing in sim/ reads errno or floating-point exception flags, and results are the
# same IEEE values.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/orca.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/src/crowd.cpp
                            PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
