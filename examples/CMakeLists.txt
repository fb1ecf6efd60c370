add_subdirectory(cli)

# evaluate_broad DIR: every orientation method on every BROAD trial CSV (docs/eskf-evaluation.md).
add_executable(evaluate_broad evaluate_broad.cpp)
target_link_libraries(evaluate_broad PRIVATE imujoint::imujoint)
imujoint_strict_warnings(evaluate_broad)

# evaluate_robust DIR [options]: the robust ESKF on BROAD, decimated / noisy / with parameter overrides (docs/robust-eskf.md).
add_executable(evaluate_robust evaluate_robust.cpp)
target_link_libraries(evaluate_robust PRIVATE imujoint::imujoint)
imujoint_strict_warnings(evaluate_robust)


# handheld_scenario [SEEDS]: online and offline on simulated hand-held recordings (docs/robust-eskf.md).
add_executable(handheld_scenario handheld_scenario.cpp)
target_link_libraries(handheld_scenario PRIVATE imujoint::imujoint)
imujoint_strict_warnings(handheld_scenario)
