# SPDX-License-Identifier: Apache-2.0
# rarm_eval: the reward-quality benchmark behind `rarm eval` (only videos in, tables out).
add_library(rarm_eval STATIC metrics.cpp perturbations.cpp evaluation.cpp report.cpp benchmark_manifest.cpp
            model_comparator.cpp pixel_features.cpp pixel_comparator.cpp mixture_comparator.cpp
            transformed_comparator.cpp slack_choice.cpp)
rarm_set_warnings(rarm_eval)
target_include_directories(rarm_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rarm_eval PUBLIC rarm PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
