# tests: Catch2 v2, one executable per library (mirrors the modules), run under CTest.
# Real-data tests read $CROWDCTL_REAL_DATA (../shared/data) in place and skip with a message
# where it is absent.
find_package(Catch2 2.13 REQUIRED CONFIG)
include(Catch)

function(crowdctl_test_suite name)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT _src)
    return()
  endif()
  add_executable(tests_${name} ${_src} ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp)
  target_include_directories(tests_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(tests_${name} PRIVATE Catch2::Catch2 ${ARGN})
  target_compile_definitions(tests_${name} PRIVATE CROWDCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CROWDCTL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(CROWDCTL_SANITIZE)
    # The natural-gesture tests walk the crowd for minutes of game time per gesture (8 min in
    # Release), and "[release]" tests are whole real-data evaluations (minutes in Release; their
    # code paths have unit tests that do run here): the sanitizer build leaves both to the
    # Release build. "~[.]" keeps the hidden diagnostics out too: a negated filter alone would
    # select them (Catch2 v2 hides "[.]" tests only when no filter is given).
    catch_discover_tests(tests_${name} DISCOVERY_MODE PRE_TEST TEST_PREFIX "${name}: "
      TEST_SPEC "~[natural]~[release]~[.]" EXTRA_ARGS --warn NoTests)
  else()
    # --warn NoTests: a test whose name filter matches nothing fails instead of passing empty.
    catch_discover_tests(tests_${name} DISCOVERY_MODE PRE_TEST TEST_PREFIX "${name}: "
      EXTRA_ARGS --warn NoTests)
  endif()
endfunction()

crowdctl_test_suite(sim sim content)
crowdctl_test_suite(content content sim)
crowdctl_test_suite(control control_lab control sim content SQLite::SQLite3)
crowdctl_test_suite(mocap mocap_lab mocap)
crowdctl_test_suite(tools sim content control_lab control mocap)
if(CROWDCTL_BUILD_GAME AND TARGET crowdctl-game)
  crowdctl_test_suite(game sim content control_lab control SQLite::SQLite3)
endif()

# CLI-level tests run the real programs: build them first.
if(TARGET tests_tools)
  add_dependencies(tests_tools crowdctl)
endif()
if(TARGET tests_game)
  add_dependencies(tests_game crowdctl-game crowdctl)
  if(TARGET crowdctl-boxing-viewer)
    add_dependencies(tests_game crowdctl-boxing-viewer)
  endif()
endif()
