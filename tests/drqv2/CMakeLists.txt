# SPDX-License-Identifier: Apache-2.0
# Tests of examples/drqv2_metaworld (CTest label drqv2). Those that simulate skip without Meta-World's assets.

find_package(GTest REQUIRED)
include(GoogleTest)

# drqv2_add_test(name [TORCH]): one gtest executable from name.cpp.
function(drqv2_add_test name)
  cmake_parse_arguments(ARG "TORCH" "" "" ${ARGN})
  add_executable(${name} ${name}.cpp)
  rarm_set_warnings(${name})
  target_link_libraries(${name} PRIVATE drqv2_core GTest::gtest_main)
  if(ARG_TORCH)
    target_link_libraries(${name} PRIVATE drqv2_agent ${TORCH_LIBRARIES})
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
  target_compile_definitions(${name} PRIVATE RARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS drqv2 DISCOVERY_TIMEOUT 60)
endfunction()

drqv2_add_test(test_temporal_ot)
drqv2_add_test(test_replay_buffer)
drqv2_add_test(test_schedule)
drqv2_add_test(test_shaped_reward)
drqv2_add_test(test_networks TORCH)
drqv2_add_test(test_training_loop TORCH)
target_link_libraries(test_training_loop PRIVATE rarm_eval)
