# crvios_warnings(target): the project's warning set, -Werror with CRVIOS_WERROR.
function(crvios_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor>)
  if(CRVIOS_SANITIZE OR CRVIOS_SANITIZE_THREAD)
    # GCC 12 reports false maybe-uninitialized warnings inside libstdc++
    # (std::regex, std::function) once the sanitizers change its inlining.
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(CRVIOS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
