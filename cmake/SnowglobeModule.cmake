# snowglobe_add_module(NAME <name> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
#
# Declares one library module: target snowglobe_<name>, alias and export name
# snowglobe::<name>, public headers in <name>/include/snowglobe/<name>/. A module may
# include only the headers of the modules it names in DEPS, which is what keeps the
# dependency graph of DESIGN.md section 1 pointing one way.
set(SNOWGLOBE_MODULES "" CACHE INTERNAL "")

function(snowglobe_set_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
    if(SNOWGLOBE_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()

# Floating-point rules every target that evaluates predicates obeys: no contraction of
# a*b+c into an FMA, no excess precision, no value-changing optimisations.
# -fno-math-errno changes no value: std::sqrt becomes the one correctly rounded
# instruction without a call for errno's sake (no code reads errno, and nothing changes
# the rounding mode, which a sqrt freed of its errno side effect could be moved across).
# README example: 1.1% fewer instructions, the same mesh.
function(snowglobe_strict_fp target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -ffp-contract=off -fno-fast-math -fno-math-errno)
    # x87 excess precision: 32-bit x86 must evaluate doubles in SSE2 registers
    # (x86-64 always does; predicates/ static_asserts FLT_EVAL_METHOD == 0).
    if(CMAKE_SYSTEM_PROCESSOR MATCHES "i.86")
      target_compile_options(${target} PRIVATE -msse2 -mfpmath=sse)
    endif()
  endif()
endfunction()

function(snowglobe_add_module)
  cmake_parse_arguments(M "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target snowglobe_${M_NAME})
  add_library(${target} ${M_SOURCES})
  add_library(snowglobe::${M_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${M_NAME}
    OUTPUT_NAME snowglobe_${M_NAME})
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  snowglobe_set_warnings(${target})
  snowglobe_strict_fp(${target})
  install(TARGETS ${target} EXPORT snowglobeTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(SNOWGLOBE_MODULES ${SNOWGLOBE_MODULES} ${target} CACHE INTERNAL "")
endfunction()
