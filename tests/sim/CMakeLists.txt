# SPDX-License-Identifier: Apache-2.0
# Tests of the Meta-World layer, label "sim". Those that simulate read the assets from
# $RARM_METAWORLD_ASSETS (a relative path is tried against the working directory, then the repository
# root) and skip with a message when it is unset or missing.
find_package(GTest REQUIRED)
include(GoogleTest)

function(rarm_add_sim_test name)
  add_executable(${name} ${name}.cpp)
  rarm_set_warnings(${name})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE rarm_sim GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE RARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             RARM_SIM_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(${name} PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

rarm_add_sim_test(test_sim_env)
rarm_add_sim_test(test_sim_render)
rarm_add_sim_test(test_sim_policies)
rarm_add_sim_test(test_sim_play)

# rarm-sim's own argument checks (no simulation): a fraction outside [0, 1] is refused with its name.
foreach(bad 1.5 -0.1 half)
  add_test(NAME RarmSim.PlayRejectsObjectShare_${bad}
           COMMAND rarm_sim_tool play --assets ${PROJECT_SOURCE_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/bad
                   --object-share ${bad})
  set_tests_properties(RarmSim.PlayRejectsObjectShare_${bad} PROPERTIES LABELS sim
                       PASS_REGULAR_EXPRESSION "--object-share must be a number from 0 to 1, got '${bad}'")
endforeach()
add_test(NAME RarmSim.BenchmarkRejectsUnknownSplit
         COMMAND rarm_sim_tool benchmark --assets ${PROJECT_SOURCE_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/bad
                 --split train)
set_tests_properties(RarmSim.BenchmarkRejectsUnknownSplit PROPERTIES LABELS sim
                     PASS_REGULAR_EXPRESSION "--split: unknown benchmark split 'train' \\(test or validation\\)")
