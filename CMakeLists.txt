cmake_minimum_required(VERSION 3.25)
project(crowdctl VERSION 0.1 LANGUAGES C CXX)

# [SECTION] Options
option(CROWDCTL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CROWDCTL_BUILD_GAME "Build the SDL2/OpenGL/ImGui game (needs a GL dev stack)" ON)
option(CROWDCTL_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(CROWDCTL_BUILD_TESTS "Build Catch2 tests" ON)
option(CROWDCTL_WERROR "Treat compiler warnings as errors (scripts/test.sh and CI turn it on)" OFF)
option(CROWDCTL_NATIVE_SIM
       "Compile the crowd step (sim/src/crowd.cpp, orca.cpp) for the build machine's CPU; OFF for binaries that must run on other x86-64 machines"
       ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

add_compile_options(-Wall -Wextra)
if(CROWDCTL_WERROR)
  add_compile_options(-Werror)
endif()
if(CROWDCTL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12 + ASan reports false -Wmaybe-uninitialized inside libstdc++ (std::function in
  # <regex>, stl_construct.h); the Release build keeps the warning on.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()
if(CROWDCTL_BUILD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# [SECTION] Dependencies (all from Debian packages, see scripts/install-deps.sh)
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(lemon CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Real-data directory for tests (../shared/data). Tests skip with a message where absent.
set(CROWDCTL_REAL_DATA "" CACHE PATH "Directory of real recordings (../shared/data); empty = tests skip")

# [SECTION] Modules
add_subdirectory(sim)
add_subdirectory(content)
add_subdirectory(control)
add_subdirectory(mocap)
add_subdirectory(tools)
if(CROWDCTL_BUILD_GAME)
  add_subdirectory(game)
endif()
if(CROWDCTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CROWDCTL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
