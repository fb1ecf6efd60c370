# Warnings for imujoint's own targets (tests, benchmarks, examples) only;
# nothing here reaches the INTERFACE target consumers link against.
function(imujoint_strict_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  elseif(MSVC)
    target_compile_options(${target} PRIVATE /W4 /WX)
  endif()
endfunction()
