# fuzz: libFuzzer targets for every loader (configure with CC=clang-14 CXX=clang++-14
# -DCROWDCTL_BUILD_FUZZ=ON). Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput.
file(GLOB FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sim content control mocap)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
