find_package(benchmark CONFIG REQUIRED)

# Every benchmarks/bench_*.cpp is its own Google Benchmark program.
file(GLOB imujoint_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source IN LISTS imujoint_bench_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE imujoint::imujoint benchmark::benchmark_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/examples)
  imujoint_strict_warnings(${name})
endforeach()
