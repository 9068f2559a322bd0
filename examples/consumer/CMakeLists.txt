# SPDX-License-Identifier: Apache-2.0
# An out-of-tree project that uses an installed rarm through find_package (CI builds it).
cmake_minimum_required(VERSION 3.22)
project(rarm_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(rarm 0.1 CONFIG REQUIRED)
add_executable(rarm_consumer main.cpp)
target_link_libraries(rarm_consumer PRIVATE rarm::rarm)
