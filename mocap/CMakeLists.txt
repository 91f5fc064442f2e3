# mocap: the motion-analysis library used by tools/ - BVH and two-person text loaders,
# forward kinematics, boxing skill graphs, interaction meshes and EMD retrieval.
# Headless: never includes SDL, OpenGL or ImGui. CGAL stays in one translation unit.
# mocap_lab (lab/, headers mocap_lab/*.h): the offline parts the boxing viewer never runs - the
# cairo figures (boxing skill graphs, interaction heat maps and maps, the adaptation figure) and
# the POT reference runner (Python). crowdctl and the tests link it; mocap links neither cairo
# nor runs Python.
file(GLOB MOCAP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER MOCAP_SOURCES EXCLUDE REGEX "_cgal\\.cpp$")
file(GLOB MOCAP_CGAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*_cgal.cpp)
add_library(mocap STATIC ${MOCAP_SOURCES})
target_include_directories(mocap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(mocap PRIVATE ${LEMON_INCLUDE_DIRS})
target_link_libraries(mocap PUBLIC Eigen3::Eigen sim PRIVATE nlohmann_json::nlohmann_json ${LEMON_LIBRARIES} Threads::Threads)
# CGAL (header-only, adds -frounding-math, ~12 s per TU): only files named *_cgal.cpp see it.
if(MOCAP_CGAL_SOURCES)
  find_package(CGAL REQUIRED)
  add_library(mocap_cgal OBJECT ${MOCAP_CGAL_SOURCES})
  target_include_directories(mocap_cgal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(mocap_cgal PRIVATE CGAL::CGAL Eigen3::Eigen sim)
  target_sources(mocap PRIVATE $<TARGET_OBJECTS:mocap_cgal>)
  target_link_libraries(mocap PRIVATE CGAL::CGAL)
endif()

file(GLOB MOCAP_LAB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lab/src/*.cpp)
add_library(mocap_lab STATIC ${MOCAP_LAB_SOURCES})
target_include_directories(mocap_lab PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/lab/include)
target_link_libraries(mocap_lab PUBLIC mocap PRIVATE PkgConfig::CAIRO)
