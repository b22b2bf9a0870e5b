# mcsweep_target_defaults(target): warnings as errors and the floating-point rules that keep one
# binary's numbers identical on every x86-64 machine (baseline SSE2 only, no -march=native, no
# fused multiply-add contraction, no fast-math). -fno-math-errno only lets sqrt compile to one
# instruction; it changes no result.
function(mcsweep_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror -ffp-contract=off
    -fno-math-errno)
  # GCC 12 reports false -Wrestrict positives inside libstdc++'s string concatenation at -O3
  # (GCC bug 105329); the warning stays on for other compilers.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()
