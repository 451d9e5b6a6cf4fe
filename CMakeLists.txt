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

# Binaries land directly in build/ (DESIGN §5 contract: build/lfd-server, build/lfd-bench, ...).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(Threads REQUIRED)

set(LFD_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(server)

include(CTest)
include(GoogleTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
