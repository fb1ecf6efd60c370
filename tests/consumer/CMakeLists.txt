# A separate project that uses imujoint the way users do.
cmake_minimum_required(VERSION 3.16)
project(imujoint_consumer LANGUAGES CXX)

set(IMUJOINT_CONSUMER_MODE "package" CACHE STRING "package | subdirectory")
if(IMUJOINT_CONSUMER_MODE STREQUAL "package")
  find_package(imujoint CONFIG REQUIRED)
else()
  add_subdirectory(${IMUJOINT_SOURCE_DIR} imujoint)
  # imujoint is not the top-level project here: it must not add its own tests.
  if(TARGET test_sora_rotation OR TARGET imujoint-cli)
    message(FATAL_ERROR "imujoint built its own tests/examples inside a consumer")
  endif()
endif()

# No compile flags or definitions may leak from imujoint into its users.
foreach(property INTERFACE_COMPILE_OPTIONS INTERFACE_COMPILE_DEFINITIONS)
  get_target_property(leaked imujoint::imujoint ${property})
  if(leaked)
    message(FATAL_ERROR "imujoint::imujoint leaks ${property}: ${leaked}")
  endif()
endforeach()

add_executable(imujoint_consumer main.cpp)
target_link_libraries(imujoint_consumer PRIVATE imujoint::imujoint)
