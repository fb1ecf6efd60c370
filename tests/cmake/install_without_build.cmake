# ctest package_install_without_build: configure imujoint into a fresh tree and run
# `cmake --install` on it without building anything, (1) with the examples off and
# (2) with them on but never built. Both must install the headers and the package
# files, and neither may install the command (it was never built).
#   cmake -DSOURCE=<imujoint source> -DWORK=<scratch dir> -P install_without_build.cmake
foreach(examples IN ITEMS OFF ON)
  set(tree ${WORK}/examples-${examples})
  file(REMOVE_RECURSE ${tree})
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE} -B ${tree}/build -DIMUJOINT_BUILD_EXAMPLES=${examples}
                          -DIMUJOINT_BUILD_TESTS=OFF -DIMUJOINT_BUILD_BENCHMARKS=OFF
                  RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "configure with IMUJOINT_BUILD_EXAMPLES=${examples} failed (${rc})")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --install ${tree}/build --prefix ${tree}/prefix
                  RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "cmake --install without a build (IMUJOINT_BUILD_EXAMPLES=${examples}) failed (${rc})")
  endif()
  file(GLOB_RECURSE config ${tree}/prefix/*/imujointConfig.cmake)
  file(GLOB_RECURSE version ${tree}/prefix/*/imujointConfigVersion.cmake)
  foreach(required IN ITEMS include/imujoint/imujoint.hpp include/imujoint/pipeline/knee_methods.hpp)
    if(NOT EXISTS ${tree}/prefix/${required})
      message(FATAL_ERROR "IMUJOINT_BUILD_EXAMPLES=${examples}: ${required} was not installed")
    endif()
  endforeach()
  if(NOT config OR NOT version)
    message(FATAL_ERROR "IMUJOINT_BUILD_EXAMPLES=${examples}: the package files were not installed")
  endif()
  if(EXISTS ${tree}/prefix/bin/imujoint)
    message(FATAL_ERROR "IMUJOINT_BUILD_EXAMPLES=${examples}: the command was installed without being built")
  endif()
  message(STATUS "IMUJOINT_BUILD_EXAMPLES=${examples}: headers and package files installed, no command")
endforeach()
file(REMOVE_RECURSE ${WORK})
