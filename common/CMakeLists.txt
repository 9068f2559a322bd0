# SPDX-License-Identifier: Apache-2.0
# What the command-line programs (rarm, rarm-sim, the RL examples) share: the progress bar on stderr and the
# option parser.
add_library(rarm_progress_bar STATIC progress_bar.cpp)
rarm_set_warnings(rarm_progress_bar)
target_include_directories(rarm_progress_bar PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_library(rarm_args STATIC args.cpp)
rarm_set_warnings(rarm_args)
target_include_directories(rarm_args PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
