# content: what the product ships - the crowd-clip library generator and the scenes.
# Scenes and clips are defined here once and used by the game, the benchmarks and the tests.
file(GLOB CONTENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(content STATIC ${CONTENT_SOURCES})
target_include_directories(content PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(content PUBLIC sim)
