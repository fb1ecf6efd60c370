add_subdirectory(cli)

# evaluate_broad DIR: every orientation method on every BROAD trial CSV (docs/eskf-evaluation.md).
add_executable(evaluate_broad evaluate_broad.cpp)
target_link_libraries(evaluate_broad PRIVATE imujoint::imujoint)
imujoint_strict_warnings(evaluate_broad)

# evaluate_robust DIR [options]: the robust ESKF on BROAD, decimated / noisy / with parameter overrides (docs/robust-eskf.md).
add_executable(evaluate_robust evaluate_robust.cpp)
target_link_libraries(evaluate_robust PRIVATE imujoint::imujoint)
imujoint_strict_warnings(evaluate_robust)

# research_orient DIR "k=v,..." ...: phase-1 research harness of issue 11 (draft online/offline variants on BROAD).
add_executable(research_orient research/research_orient.cpp)
target_link_libraries(research_orient PRIVATE imujoint::imujoint)
imujoint_strict_warnings(research_orient)
add_executable(research_handheld research/research_handheld.cpp)
target_link_libraries(research_handheld PRIVATE imujoint::imujoint)
imujoint_strict_warnings(research_handheld)

# handheld_scenario [SEEDS]: online and offline on simulated hand-held recordings (docs/robust-eskf.md).
add_executable(handheld_scenario handheld_scenario.cpp)
target_link_libraries(handheld_scenario PRIVATE imujoint::imujoint)
imujoint_strict_warnings(handheld_scenario)
