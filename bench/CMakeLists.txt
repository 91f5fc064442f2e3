# bench: `crowdctl bench ...` (src/, the library crowdctl_bench that crowdctl links), the
# reference scripts the benchmarks run (gmm_sklearn.py: scikit-learn; emd_pot.py: POT), the
# recorded runs (results/, one JSON file per run) and the script that tabulates them
# (tabulate.py).
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(crowdctl_bench STATIC ${BENCH_SOURCES})
target_include_directories(crowdctl_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(crowdctl_bench PUBLIC sim content control_lab control mocap_lab mocap crowdctl_cli
  crowdctl_cli_util CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::CAIRO Threads::Threads)

# DetourCrowd (Debian librecast-dev) for `crowdctl bench sim`'s side-by-side runs. Only the
# benchmarks link DetourCrowd; sim links Recast and Detour for its navigation mesh (sim/nav.h).
find_path(RECAST_INCLUDE_DIR DetourCrowd.h PATH_SUFFIXES recastnavigation REQUIRED)
find_library(DETOUR_CROWD_LIBRARY DetourCrowd REQUIRED)
find_library(DETOUR_LIBRARY Detour REQUIRED)
target_include_directories(crowdctl_bench PRIVATE ${RECAST_INCLUDE_DIR})
target_link_libraries(crowdctl_bench PUBLIC ${DETOUR_CROWD_LIBRARY} ${DETOUR_LIBRARY})
