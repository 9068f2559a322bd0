# SPDX-License-Identifier: Apache-2.0
# What the command-line tools (rarm, rarm-sim) share: the progress bar on stderr.
add_library(rarm_progress_bar STATIC progress_bar.cpp)
rarm_set_warnings(rarm_progress_bar)
target_include_directories(rarm_progress_bar PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
