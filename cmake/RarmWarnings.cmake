# SPDX-License-Identifier: Apache-2.0
# rarm_set_warnings(target): the project's warning set, errors with RARM_WERROR.
function(rarm_set_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
    if(RARM_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  elseif(MSVC)
    target_compile_options(${target} PRIVATE /W4 $<$<BOOL:${RARM_WERROR}>:/WX>)
  endif()
endfunction()
