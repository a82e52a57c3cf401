# Fuzz harnesses (harness.hpp). The normal build compiles them into the
# corpus replay test (label fuzz). With CRVIOS_FUZZ_LIBFUZZER (clang only,
# scripts/fuzz.sh) each harness also becomes a libFuzzer executable
# fuzz_<harness>.
option(CRVIOS_FUZZ_LIBFUZZER "Build the libFuzzer executables (clang, -fsanitize=fuzzer)" OFF)
set(CRVIOS_FUZZ_HARNESSES profile euroc_csv trajectory sensor_yaml plugin_abi)

add_library(crvios_fuzz_harnesses STATIC readers.cpp plugin_abi.cpp)
# The CSV and sensor.yaml readers are internal to the dataset module.
target_include_directories(crvios_fuzz_harnesses PRIVATE ${PROJECT_SOURCE_DIR}/host/src)
target_link_libraries(crvios_fuzz_harnesses PUBLIC crvios_host_profile crvios_host_dataset crvios_host_eval
  crvios_host_plugin_host crvios_host_run)
crvios_warnings(crvios_fuzz_harnesses)

if(CRVIOS_FUZZ_LIBFUZZER)
  foreach(harness ${CRVIOS_FUZZ_HARNESSES})
    add_executable(fuzz_${harness} libfuzzer_entry.cpp)
    target_compile_definitions(fuzz_${harness} PRIVATE CRVIOS_FUZZ_HARNESS=${harness})
    target_link_libraries(fuzz_${harness} PRIVATE crvios_fuzz_harnesses)
    target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
  endforeach()
else()
  add_executable(fuzz_replay replay.cpp)
  target_link_libraries(fuzz_replay PRIVATE crvios_fuzz_harnesses)
  crvios_warnings(fuzz_replay)
  add_test(NAME fuzz.replay COMMAND fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
  set_tests_properties(fuzz.replay PROPERTIES LABELS fuzz TIMEOUT 60)
endif()
