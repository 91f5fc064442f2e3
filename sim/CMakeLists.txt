# sim: crowds - GMM crowd-motion representation, EM fitting, agents, avoidance, obstacles.
# Headless: never includes SDL, OpenGL or ImGui.
file(GLOB SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sim STATIC ${SIM_SOURCES})
target_include_directories(sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(sim PRIVATE ${LEMON_INCLUDE_DIRS})
target_link_libraries(sim PUBLIC Eigen3::Eigen Threads::Threads PRIVATE nlohmann_json::nlohmann_json ${LEMON_LIBRARIES})
# Navigation meshes (sim/nav.h): Recast builds them, Detour queries them (Debian librecast-dev).
# Their headers stay private to sim/src; the public API is sim's own.
find_path(RECAST_INCLUDE_DIR Recast.h PATH_SUFFIXES recastnavigation REQUIRED)
find_library(RECAST_LIBRARY Recast REQUIRED)
find_library(DETOUR_LIBRARY Detour REQUIRED)
target_include_directories(sim PRIVATE ${RECAST_INCLUDE_DIR})
target_link_libraries(sim PRIVATE ${RECAST_LIBRARY} ${DETOUR_LIBRARY})
# The simulator's inner loops (ORCA half-planes, neighbour search) are written branch-free for
# the vectoriser; it may only if-convert and vectorise sqrt/division when they cannot set errno
# or trap. Nothing in sim/ reads errno or floating-point exception flags, and results are the
# same IEEE values.
# No contraction into fused multiply-adds anywhere in the step: the results are then the same
# bits with and without the machine's own instruction set below.
set(SIM_STEP_OPTIONS -fno-math-errno -fno-trapping-math -ffp-contract=off)
# CROWDCTL_NATIVE_SIM: the step for this machine's CPU (-march=native). Bit-identical results
# (no FMA, see above; checked with the position hash of the 1,000- and 10,000-agent circles),
# about 5 % faster on the project machine (AVX-512 masks and registers in the ORCA kernels and
# linear programs; docs/sim-synthesis.md). Such a binary may not run on an older CPU.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native CROWDCTL_HAVE_MARCH_NATIVE)
if(CROWDCTL_NATIVE_SIM AND CROWDCTL_HAVE_MARCH_NATIVE)
  list(APPEND SIM_STEP_OPTIONS -march=native)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/crowd.cpp PROPERTIES
                              COMPILE_DEFINITIONS SIM_STEP_NATIVE)
  message(STATUS "sim: crowd step compiled with -march=native (CROWDCTL_NATIVE_SIM)")
endif()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/orca.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/src/crowd.cpp
                            PROPERTIES COMPILE_OPTIONS "${SIM_STEP_OPTIONS}")
