# crvios_warnings(target): the project's warning set, -Werror with CRVIOS_WERROR.
# GCC is the compiler of the normal build; clang builds the sanitizer run in
# CI (scripts/test.sh) because it compiles the instrumented code in half
# GCC's time, so both sets must stay clean.
function(crvios_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor>)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # Clang has no -Wshadow=local (its -Wshadow also flags members and globals).
    target_compile_options(${target} PRIVATE -Wshadow=local)
    if(CMAKE_UNITY_BUILD)
      # A unity build includes the .cpp files, so GCC takes them for headers
      # and flags every class holding a type of the file's anonymous namespace.
      target_compile_options(${target} PRIVATE -Wno-subobject-linkage)
    endif()
    if(CRVIOS_SANITIZE OR CRVIOS_SANITIZE_THREAD)
      # GCC 12 reports false maybe-uninitialized warnings inside libstdc++
      # (std::regex, std::function) once the sanitizers change its inlining.
      target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
    endif()
  endif()
  if(CRVIOS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
