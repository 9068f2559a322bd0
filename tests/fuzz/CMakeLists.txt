# SPDX-License-Identifier: Apache-2.0
# libFuzzer harnesses (RARM_BUILD_FUZZ=ON, clang); run.sh runs them on their seed corpora.
foreach(harness fuzz_safetensors fuzz_config fuzz_manifest fuzz_image_folder)
  add_executable(${harness} ${harness}.cpp)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${harness} PRIVATE rarm_testutil)
endforeach()
target_link_libraries(fuzz_manifest PRIVATE rarm_eval)
