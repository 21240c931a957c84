# The AVX-512 build of the pair loop (core/kernels_avx512.cpp) must define no global or
# weak symbol outside its own namespaces: an AVX-512 copy of an inline function shared with
# the generic code (contact_force_fixed, std::min...) would be merged with the generic one
# at link time and could then run on a CPU without AVX-512.
#   cmake -DNM=nm -DOBJECTS=a.o:b.o:... -P check_kernel_isolation.cmake
string(REPLACE ":" ";" objects "${OBJECTS}")
set(object "")
foreach(o IN LISTS objects)
  if(o MATCHES "kernels_avx512\\.cpp\\.o(bj)?$")
    set(object "${o}")
  endif()
endforeach()
if(object STREQUAL "")
  message(FATAL_ERROR "no kernels_avx512 object among ${OBJECTS}")
endif()
execute_process(COMMAND "${NM}" -C --defined-only "${object}" OUTPUT_VARIABLE out
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${object}")
endif()
string(REPLACE "\n" ";" lines "${out}")
set(entries 0)
set(bad "")
foreach(line IN LISTS lines)
  # "ADDRESS TYPE NAME": upper-case types and u are visible to the linker
  if(line MATCHES "^[0-9a-fA-F]+ ([A-Zu]) (.*)$")
    set(type "${CMAKE_MATCH_1}")
    set(name "${CMAKE_MATCH_2}")
    if(name MATCHES "forceline::core::(avx512|kernel_avx512)::")
      math(EXPR entries "${entries} + 1")
    elseif(name STREQUAL "__clang_call_terminate")
      # clang -O0's helper: two calls (__cxa_begin_catch, std::terminate), no vector code
    else()
      string(APPEND bad "\n  ${type} ${name}")
    endif()
  endif()
endforeach()
if(NOT bad STREQUAL "")
  message(FATAL_ERROR "${object} defines symbols outside the AVX-512 namespaces:${bad}")
endif()
if(entries LESS 4)
  message(FATAL_ERROR "${object}: ${entries} entry points, expected the 4 instantiations")
endif()
message(STATUS "${object}: ${entries} symbols, in forceline::core::avx512 or kernel_avx512")
