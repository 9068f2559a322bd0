# SPDX-License-Identifier: Apache-2.0
# The Meta-World simulation layer: rarm_sim (MuJoCo 2.2.2 + OSMesa), the rarm-sim tool and its tests.
# Skipped, with a message, when libmujoco or OSMesa is missing; the core library never depends on it.

find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
endif()
if(NOT OSMESA_FOUND)
  find_path(OSMESA_INCLUDE_DIR GL/osmesa.h)
  find_library(OSMESA_LIBRARY OSMesa)
endif()

if(NOT MUJOCO_INCLUDE_DIR OR NOT MUJOCO_LIBRARY)
  message(WARNING "rarm: libmujoco not found (Debian: apt-get install libmujoco-dev); "
                  "skipping rarm_sim, rarm-sim and the sim tests")
  return()
endif()
if(NOT OSMESA_FOUND AND (NOT OSMESA_INCLUDE_DIR OR NOT OSMESA_LIBRARY))
  message(WARNING "rarm: OSMesa not found (Debian: apt-get install libosmesa6-dev); "
                  "skipping rarm_sim, rarm-sim and the sim tests")
  return()
endif()
message(STATUS "rarm: Meta-World simulation layer with ${MUJOCO_LIBRARY}")

add_library(rarm_sim STATIC
  src/rng.cpp
  src/mujoco_support.cpp
  src/sawyer_control.cpp
  src/mujoco_env.cpp
  src/play.cpp
  src/renderer.cpp
  src/episode.cpp
  src/state_observation.cpp
  src/shaped_reward.cpp
  src/benchmark_plan.cpp
  src/tasks/task.cpp
  src/tasks/drawer_open.cpp
  src/tasks/button_press_wall.cpp
  src/tasks/coffee_pull.cpp
  src/tasks/soccer.cpp
  src/policies/scripted_policy.cpp
  src/policies/policy_registry.cpp
  src/policies/drawer_open_policies.cpp
  src/policies/button_press_wall_policies.cpp
  src/policies/coffee_pull_policies.cpp
  src/policies/soccer_policies.cpp
)
rarm_set_warnings(rarm_sim)
target_include_directories(rarm_sim
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${MUJOCO_INCLUDE_DIR}
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Only one GL provider may be in the process: MuJoCo resolves GL through OSMesaGetProcAddress.
if(OSMESA_FOUND)
  target_link_libraries(rarm_sim PUBLIC ${MUJOCO_LIBRARY} PRIVATE PkgConfig::OSMESA)
else()
  target_include_directories(rarm_sim PRIVATE ${OSMESA_INCLUDE_DIR})
  target_link_libraries(rarm_sim PUBLIC ${MUJOCO_LIBRARY} PRIVATE ${OSMESA_LIBRARY})
endif()

add_executable(rarm_sim_tool
  tool/main.cpp
  tool/options.cpp
  tool/frame_writer.cpp
  tool/recorder.cpp
  tool/cmd_list.cpp
  tool/cmd_render.cpp
  tool/cmd_benchmark.cpp
  tool/cmd_timing.cpp
  tool/cmd_play.cpp
)
set_target_properties(rarm_sim_tool PROPERTIES OUTPUT_NAME rarm-sim)
rarm_set_warnings(rarm_sim_tool)
target_link_libraries(rarm_sim_tool PRIVATE rarm_sim rarm_progress_bar nlohmann_json::nlohmann_json ${OpenCV_LIBS})

if(RARM_BUILD_TESTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/sim ${CMAKE_BINARY_DIR}/tests/sim)
endif()
