# vsa.LaneKernel.Avx2ObjectSharesNoAvx2Code: the AVX2 copy of the lockstep kernel may
# only export code the linker cannot hand to a baseline caller. Every global or weak
# function it defines (the shared headers' inline functions that this build emitted out
# of line) must be free of VEX-encoded (AVX) instructions, except its factory
# new_kernel_avx2, whose name is its own and which is called only on an AVX2 CPU; the
# kernel's own AVX2 code must all have internal linkage. See vsa_lane_kernel.cpp.
# Usage: cmake -DOBJECT=<object file> -DNM=<nm> -DOBJDUMP=<objdump> -P this file
execute_process(COMMAND ${NM} --defined-only ${OBJECT} OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${OBJECT}")
endif()
string(REPLACE "\n" ";" lines "${symbols}")
set(checked 0)
set(bad "")
foreach(line IN LISTS lines)
  if(line MATCHES "^[0-9a-f]+ ([TWVu]) (.+)$")
    set(sym "${CMAKE_MATCH_2}")
    if(sym MATCHES "new_kernel_avx2")
      continue()
    endif()
    execute_process(COMMAND ${OBJDUMP} -d --no-show-raw-insn --disassemble=${sym} ${OBJECT}
      OUTPUT_VARIABLE code)
    math(EXPR checked "${checked} + 1")
    if(code MATCHES "\n[ ]+[0-9a-f]+:[ \t]+v[a-z]")
      list(APPEND bad "${sym}")
    endif()
  endif()
endforeach()
if(NOT symbols MATCHES "new_kernel_avx2")
  message(FATAL_ERROR "no new_kernel_avx2 in ${OBJECT}: is it the AVX2 kernel object?")
endif()
if(bad)
  message(FATAL_ERROR "AVX2 code in exported functions of the AVX2 kernel (a baseline caller could get it): ${bad}")
endif()
message(STATUS "${checked} exported functions, none with AVX2 code")
