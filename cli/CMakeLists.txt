# SPDX-License-Identifier: Apache-2.0
add_executable(rarm_cli
  main.cpp
  plots.cpp
  pipeline.cpp
  comparator_spec.cpp
  step_output.cpp
  cmd_score.cpp
  cmd_calibrate.cpp
  cmd_compare.cpp
  cmd_info.cpp
  cmd_eval.cpp
  cmd_adapt.cpp
  cmd_choose_slack.cpp
  cmd_demo.cpp
  self_replay.cpp
)
set_target_properties(rarm_cli PROPERTIES OUTPUT_NAME rarm)
rarm_set_warnings(rarm_cli)
# Where `rarm adapt` finds train/adapt.py unless $RARM_TOOLS_DIR says otherwise.
# Where `rarm demo` finds its episodes unless $RARM_DEMO_DIR says otherwise.
target_compile_definitions(rarm_cli PRIVATE RARM_SOURCE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools"
                                            RARM_SOURCE_DEMO_DIR="${PROJECT_SOURCE_DIR}/data/demo")
target_link_libraries(rarm_cli PRIVATE rarm::rarm rarm_eval rarm_args rarm_progress_bar nlohmann_json::nlohmann_json ${OpenCV_LIBS})
install(TARGETS rarm_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
