add_subdirectory(cli)

# The BROAD evaluation programs (not needed by the tests; the asan preset leaves them out).
option(IMUJOINT_BUILD_EVALUATIONS "Build evaluate_broad and evaluate_robust" ON)
if(NOT IMUJOINT_BUILD_EVALUATIONS)
  return()
endif()

# evaluate_broad DIR: every orientation method on every BROAD trial CSV (docs/eskf-evaluation.md).
add_executable(evaluate_broad evaluate_broad.cpp)
target_link_libraries(evaluate_broad PRIVATE imujoint::imujoint)
imujoint_strict_warnings(evaluate_broad)

# evaluate_robust DIR [options]: the robust ESKF on BROAD, decimated / noisy / with parameter overrides (docs/robust-eskf.md).
add_executable(evaluate_robust evaluate_robust.cpp)
target_link_libraries(evaluate_robust PRIVATE imujoint::imujoint)
imujoint_strict_warnings(evaluate_robust)
