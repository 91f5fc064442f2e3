# fuzz: libFuzzer targets for every loader (configure with CC=clang-14 CXX=clang++-14
# -DCROWDCTL_BUILD_FUZZ=ON). Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput.
file(GLOB FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sim content control mocap)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()

# The option-parsing targets link their program's command line: crowdctl's subcommands
# (tools/crowdctl and bench/src, callbacks removed in the target) and the game's options parser
# alone (no SDL: game/options.cpp needs only CLI11 and sim/file_io.h).
if(TARGET fuzz_options_crowdctl)
  target_link_libraries(fuzz_options_crowdctl PRIVATE crowdctl_commands)
endif()
if(TARGET fuzz_options_game)
  target_sources(fuzz_options_game PRIVATE ${PROJECT_SOURCE_DIR}/game/options.cpp)
  target_include_directories(fuzz_options_game PRIVATE ${PROJECT_SOURCE_DIR}/game)
  target_link_libraries(fuzz_options_game PRIVATE crowdctl_cli CLI11::CLI11)
endif()
