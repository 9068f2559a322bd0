# SPDX-License-Identifier: Apache-2.0
# DrQ-v2 on Meta-World, rewarded by RARM or a baseline. Needs libtorch (Debian: libtorch-dev), SuiteSparse's
# CHOLMOD (libsuitesparse-dev, for TemporalOT) and the simulation layer; the core library needs none of them.

find_package(Torch QUIET)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
find_library(SUITESPARSE_CONFIG_LIBRARY suitesparseconfig)
if(NOT Torch_FOUND OR NOT CHOLMOD_INCLUDE_DIR OR NOT CHOLMOD_LIBRARY OR NOT TARGET rarm_sim)
  message(WARNING "rarm: examples/drqv2_metaworld needs libtorch-dev, libsuitesparse-dev and the simulation layer; "
                  "skipping it")
  return()
endif()
message(STATUS "rarm: examples/drqv2_metaworld with torch ${Torch_VERSION}")

# What the loop, the rewards and the environment need; free of torch, so that it compiles fast.
add_library(drqv2_core STATIC
  schedule.cpp
  temporal_ot.cpp
  metaworld_env.cpp
  reward_sources.cpp
  demonstration.cpp
)
rarm_set_warnings(drqv2_core)
target_include_directories(drqv2_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(drqv2_core PUBLIC rarm::rarm rarm_sim ${OpenCV_LIBS}
                      PRIVATE rarm_eval ${CHOLMOD_LIBRARY} ${SUITESPARSE_CONFIG_LIBRARY})

# The agent and the loop that drives it.
add_library(drqv2_agent STATIC agent.cpp networks.cpp trainer.cpp)
target_include_directories(drqv2_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(drqv2_agent PUBLIC drqv2_core PRIVATE ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
rarm_set_warnings(drqv2_agent)

add_executable(drqv2_metaworld main.cpp)
set_target_properties(drqv2_metaworld PROPERTIES OUTPUT_NAME drqv2-metaworld)
target_link_libraries(drqv2_metaworld PRIVATE drqv2_agent rarm_args)
rarm_set_warnings(drqv2_metaworld)

if(RARM_BUILD_TESTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/drqv2 ${CMAKE_BINARY_DIR}/tests/drqv2)
endif()
