# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.22)
project(rarm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RARM_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(RARM_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(RARM_BUILD_CLI "Build the rarm command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(RARM_BUILD_PYTHON "Build the Python bindings (pybind11, /usr/bin/python3)" ${PROJECT_IS_TOP_LEVEL})
option(RARM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RARM_WERROR "Treat warnings as errors" OFF)
option(RARM_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(RarmWarnings)
include(RarmSanitizers)
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/include/rarm/version.h @ONLY)
add_subdirectory(src)
add_subdirectory(eval)

if(RARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RARM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(RarmInstall)
