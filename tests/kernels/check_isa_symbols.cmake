# SPDX-License-Identifier: Apache-2.0
# Fails when an object of kernel set SET defines a weak (linker-merged) symbol outside the set's
# namespaces rarm::kernels::SET and Eigen_SET: the linker could then give code built with that set's
# instructions to callers running on CPUs without them.
execute_process(COMMAND ${NM} -C --defined-only ${OBJECTS} OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${OBJECTS}")
endif()
string(REPLACE "\n" ";" lines "${symbols}")
set(leaks "")
foreach(line ${lines})
  if(line MATCHES "^[0-9a-f]+ [WVu] (.*)$")
    set(name "${CMAKE_MATCH_1}")
    # The personality-routine reference is emitted by every C++ object with exceptions; it holds no code.
    if(NOT name MATCHES "Eigen_${SET}::|rarm::kernels::${SET}::|^DW\\.ref\\.__gxx_personality_v0$")
      string(APPEND leaks "  ${name}\n")
    endif()
  endif()
endforeach()
if(leaks)
  message(FATAL_ERROR "kernel set ${SET} shares symbols with the rest of the binary:\n${leaks}")
endif()
message(STATUS "kernel set ${SET}: no shared symbols")
