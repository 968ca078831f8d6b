cmake_minimum_required(VERSION 3.25)
project(ecoflight VERSION 0.1.0 DESCRIPTION "Minimum-energy co-simulation of a battery-electric delivery quadrotor" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ECOFLIGHT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ECOFLIGHT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ECOFLIGHT_WERROR "Treat compiler warnings as errors" OFF)

# Every dependency comes from Debian 12's packages (see README.md).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)

add_library(ecoflight_warnings INTERFACE)
target_compile_options(ecoflight_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
                       $<$<BOOL:${ECOFLIGHT_WERROR}>:-Werror>)

add_subdirectory(common)
add_subdirectory(services)

if(ECOFLIGHT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
