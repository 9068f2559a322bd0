# SPDX-License-Identifier: Apache-2.0
find_package(GTest REQUIRED)
include(GoogleTest)

# Test-only helpers: golden-file access and the parity check.
add_library(rarm_testutil STATIC testutil/golden.cpp)
target_include_directories(rarm_testutil PUBLIC ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rarm_testutil PUBLIC rarm rarm_synthetic GTest::gtest Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_definitions(rarm_testutil PUBLIC
  RARM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  RARM_SHIPPED_MODEL="${PROJECT_SOURCE_DIR}/models/rarm-tiny.safetensors"
  RARM_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/data/samples"
  RARM_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# rarm_add_test(layer/name LABEL label): one gtest executable `name` from layer/name.cpp, its cases registered
# with ctest. The folders are the layers: core, kernels, loader, session, eval (rarm eval's comparators and
# metrics) and experimental (the options beyond the paper).
function(rarm_add_test path)
  cmake_parse_arguments(ARG "" "LABEL" "" ${ARGN})
  get_filename_component(name ${path} NAME)
  add_executable(${name} ${path}.cpp)
  rarm_set_warnings(${name})
  target_link_libraries(${name} PRIVATE rarm_testutil GTest::gtest_main ${OpenCV_LIBS})
  gtest_discover_tests(${name} PROPERTIES LABELS ${ARG_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

rarm_add_test(loader/test_safetensors LABEL loader)
rarm_add_test(loader/test_config LABEL loader)
rarm_add_test(loader/test_weights LABEL loader)
rarm_add_test(core/test_thread_pool LABEL unit)
rarm_add_test(core/test_layers LABEL unit)
rarm_add_test(core/test_golden LABEL golden)
rarm_add_test(core/test_progress_gate LABEL unit)
rarm_add_test(experimental/test_match_tracking LABEL unit)
rarm_add_test(session/test_session LABEL session)
rarm_add_test(session/test_video LABEL session)
rarm_add_test(session/test_multi_camera LABEL session)

if(RARM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

rarm_add_test(eval/test_metrics LABEL unit)
target_link_libraries(test_metrics PRIVATE rarm_eval)
rarm_add_test(eval/test_pixel_comparator LABEL unit)
target_link_libraries(test_pixel_comparator PRIVATE rarm_eval)
rarm_add_test(eval/test_slack_choice LABEL unit)
target_link_libraries(test_slack_choice PRIVATE rarm_eval)
rarm_add_test(eval/test_mixture_comparator LABEL unit)
target_link_libraries(test_mixture_comparator PRIVATE rarm_eval)
rarm_add_test(experimental/test_rebase LABEL unit)
target_link_libraries(test_rebase PRIVATE rarm_eval)
rarm_add_test(experimental/test_colour_match LABEL unit)
target_link_libraries(test_colour_match PRIVATE rarm_eval)
rarm_add_test(experimental/test_view_align LABEL unit)
target_link_libraries(test_view_align PRIVATE rarm_eval)
rarm_add_test(experimental/test_focus LABEL unit)
target_link_libraries(test_focus PRIVATE rarm_eval)
rarm_add_test(experimental/test_overlay_repair LABEL unit)

rarm_add_test(kernels/test_kernels LABEL unit)

# rarm relabel's readers and writers, where the tool was built with HDF5.
if(TARGET rarm_relabel)
  rarm_add_test(relabel/test_relabel LABEL relabel)
  target_link_libraries(test_relabel PRIVATE rarm_relabel HDF5::HDF5)
endif()

# No template compiled with a kernel set's instruction flags may be shared with the rest of the binary:
# every weak symbol an ISA object defines must belong to that set's own namespaces.
foreach(set ${RARM_KERNEL_SETS})
  add_test(NAME IsaSymbols.${set}
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DSET=${set}
                   "-DOBJECTS=$<TARGET_OBJECTS:rarm_kernels_${set}>"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/kernels/check_isa_symbols.cmake)
  set_tests_properties(IsaSymbols.${set} PROPERTIES LABELS unit)
endforeach()

# Replaces malloc for its whole process, so it runs alone and never under the sanitizers.
if(NOT RARM_SANITIZE)
  rarm_add_test(session/test_no_allocation LABEL session)
endif()
