# SPDX-License-Identifier: Apache-2.0
# RARM_SANITIZE=ON instruments every target of the build with ASan + UBSan; UB aborts the test.
# RARM_SANITIZE_THREAD=ON instruments every target with ThreadSanitizer instead (not with RARM_SANITIZE).
# RARM_BUILD_FUZZ=ON adds libFuzzer's coverage instrumentation to every target, the library included, so
# the fuzzers are guided by the code they test; the harnesses link libFuzzer itself (tests/fuzz).
if(RARM_SANITIZE OR RARM_SANITIZE_THREAD OR RARM_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "RARM_SANITIZE, RARM_SANITIZE_THREAD and RARM_BUILD_FUZZ need GCC or Clang")
  endif()
  add_compile_options(-fno-omit-frame-pointer)
endif()
if(RARM_SANITIZE AND RARM_SANITIZE_THREAD)
  message(FATAL_ERROR "RARM_SANITIZE and RARM_SANITIZE_THREAD exclude each other")
endif()
if(RARM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RARM_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread)
  add_link_options(-fsanitize=thread)
endif()
if(RARM_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RARM_BUILD_FUZZ needs clang (libFuzzer)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
