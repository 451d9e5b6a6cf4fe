cmake_minimum_required(VERSION 3.20)
project(lfd LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra -Wpedantic)

# Sanitizer and fuzzing builds (CMakePresets.json: "asan"). LFD_SANITIZE builds everything with
# AddressSanitizer and UndefinedBehaviorSanitizer and registers only the core, server and fuzz tests;
# LFD_FUZZ (clang only) adds libFuzzer targets under tests/fuzz.
option(LFD_SANITIZE "build with -fsanitize=address,undefined" OFF)
option(LFD_FUZZ "build the libFuzzer targets (clang)" OFF)
option(LFD_WEB "build the dashboard with npm (web/dist)" ON)
if(LFD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(LFD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LFD_FUZZ needs clang++ (libFuzzer): cmake --preset asan")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Binaries land directly in build/ (DESIGN §5 contract: build/lfd-server, build/lfd-bench, ...).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(Threads REQUIRED)

# Precompiled headers: Eigen, nlohmann-json and the standard library parsed once per library (and
# GoogleTest once for all the tests) instead of once per file. LFD_PCH=OFF builds without.
option(LFD_PCH "precompile the common headers" ON)
set(LFD_PCH_HEADERS <algorithm> <functional> <map> <memory> <optional> <string> <vector> <Eigen/Dense> <Eigen/Geometry> <nlohmann/json.hpp>)
# A C++20 target compiles with lfd_core's precompiled headers (lfd_core's own, target_precompile_headers below).
function(lfd_use_pch)
  if(LFD_PCH)
    foreach(t ${ARGN})
      target_precompile_headers(${t} REUSE_FROM lfd_core)
    endforeach()
  endif()
endfunction()

set(LFD_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(server)

include(CTest)
include(GoogleTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
