find_package(doctest CONFIG REQUIRED)

# One doctest main shared by every test program.
add_library(imujoint_test_main OBJECT doctest_main.cpp)
target_link_libraries(imujoint_test_main PUBLIC imujoint::imujoint doctest::doctest)
imujoint_strict_warnings(imujoint_test_main)

# Every tests/test_*.cpp is its own program and its own ctest entry, so a part
# can be built and run alone: cmake --build build --target test_sora_rotation
file(GLOB imujoint_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source IN LISTS imujoint_test_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE imujoint_test_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    IMUJOINT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  imujoint_strict_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
endforeach()

# ---- the imujoint command against bad arguments and hostile files (tests/cli/test_cli.sh)
if(TARGET imujoint-cli)
  add_test(NAME cli_errors
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:imujoint-cli>
            ${CMAKE_CURRENT_BINARY_DIR}/cli-scratch)
endif()

# ---- the package as a consumer sees it ----------------------------------------
# 1. stage an install of this build tree, 2. configure/build/run a separate
# project against it with find_package, 3. the same project via add_subdirectory.
set(IMUJOINT_STAGE ${CMAKE_BINARY_DIR}/consumer-stage)
add_test(NAME package_stage_install
  COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${IMUJOINT_STAGE})
set_tests_properties(package_stage_install PROPERTIES FIXTURES_SETUP imujoint_stage)

add_test(NAME package_consumer_find_package
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_BINARY_DIR}/consumer-package
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DIMUJOINT_CONSUMER_MODE=package -DCMAKE_PREFIX_PATH=${IMUJOINT_STAGE}
                    -DCMAKE_BUILD_TYPE=Release
    --test-command imujoint_consumer)
set_tests_properties(package_consumer_find_package PROPERTIES FIXTURES_REQUIRED imujoint_stage)

add_test(NAME package_consumer_add_subdirectory
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_BINARY_DIR}/consumer-subdirectory
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DIMUJOINT_CONSUMER_MODE=subdirectory -DIMUJOINT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                    -DCMAKE_BUILD_TYPE=Release
    --test-command imujoint_consumer)
