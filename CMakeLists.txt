cmake_minimum_required(VERSION 3.16)
project(imujoint VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Joint angles from two body-worn IMUs (header-only, Eigen)")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 CONFIG REQUIRED)
# std::thread in the brute-force misalignment search (alignment/misalignment_search.hpp).
find_package(Threads REQUIRED)
if(Eigen3_VERSION VERSION_LESS 3.4)
  message(FATAL_ERROR "imujoint needs Eigen >= 3.4, found ${Eigen3_VERSION}")
endif()

add_library(imujoint INTERFACE)
add_library(imujoint::imujoint ALIAS imujoint)
target_include_directories(imujoint INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(imujoint INTERFACE cxx_std_17)
target_link_libraries(imujoint INTERFACE Eigen3::Eigen Threads::Threads)

# ---- install ---------------------------------------------------------------
set(IMUJOINT_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/imujoint)
install(DIRECTORY include/imujoint DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS imujoint EXPORT imujointTargets)
install(EXPORT imujointTargets NAMESPACE imujoint:: DESTINATION ${IMUJOINT_CMAKE_DIR})
configure_package_config_file(cmake/imujointConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/imujointConfig.cmake
  INSTALL_DESTINATION ${IMUJOINT_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/imujointConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/imujointConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/imujointConfigVersion.cmake
        DESTINATION ${IMUJOINT_CMAKE_DIR})

# ---- our own targets: on by default only when imujoint is the top-level project
# (a project that add_subdirectory()s imujoint gets the library alone unless it
# asks for more).
string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" IMUJOINT_IS_TOP_LEVEL)
option(IMUJOINT_BUILD_TESTS "Build the tests" ${IMUJOINT_IS_TOP_LEVEL})
option(IMUJOINT_BUILD_BENCHMARKS "Build the benchmarks" ${IMUJOINT_IS_TOP_LEVEL})
option(IMUJOINT_BUILD_EXAMPLES "Build the examples and the imujoint command" ${IMUJOINT_IS_TOP_LEVEL})
option(IMUJOINT_HEADER_CHECK "ctest: compile every public header alone, and all of them in both orders" ON)
if(IMUJOINT_BUILD_TESTS OR IMUJOINT_BUILD_BENCHMARKS OR IMUJOINT_BUILD_EXAMPLES)
  include(cmake/imujointWarnings.cmake)
endif()
if(IMUJOINT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(IMUJOINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IMUJOINT_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
