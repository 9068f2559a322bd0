# SPDX-License-Identifier: Apache-2.0
add_executable(encoder_latency encoder_latency.cpp)
rarm_set_warnings(encoder_latency)
target_include_directories(encoder_latency PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(encoder_latency PRIVATE rarm Eigen3::Eigen)
