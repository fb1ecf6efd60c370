add_subdirectory(cli)

# evaluate_broad DIR: every orientation method on every BROAD trial CSV (docs/eskf-evaluation.md).
add_executable(evaluate_broad evaluate_broad.cpp)
target_link_libraries(evaluate_broad PRIVATE imujoint::imujoint)
imujoint_strict_warnings(evaluate_broad)
