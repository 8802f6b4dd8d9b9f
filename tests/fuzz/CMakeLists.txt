# Fuzzing (issue 6): one libFuzzer target per input path, built only with STRAPDOWN_FUZZ=ON (clang).
# Everything else in this build is compiled with -fsanitize=fuzzer-no-link,address,undefined (top
# level); the targets link libFuzzer's main. ctest runs each for a short, bounded time on a copy of
# its seed corpus (label fuzz); tools/fuzz.sh runs them longer and prints the statistics.
set(STRAPDOWN_FUZZ_SECONDS 15 CACHE STRING "Seconds each fuzz target runs under ctest")

function(strapdown_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPENDS" ${ARGN})
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  target_include_directories(${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name}_fuzz PRIVATE ${ARG_DEPENDS})
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/ctest-${name})
  add_test(NAME ${name}_fuzz
           COMMAND sh -c "rm -rf '${work}' && mkdir -p '${work}/corpus' && cp '${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/'* '${work}/corpus/' && exec '$<TARGET_FILE:${name}_fuzz>' -max_total_time=${STRAPDOWN_FUZZ_SECONDS} -timeout=5 -print_final_stats=1 '-artifact_prefix=${work}/' '${work}/corpus'")
  set_tests_properties(${name}_fuzz PROPERTIES LABELS "fuzz" TIMEOUT 300
    ENVIRONMENT "ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1;UBSAN_OPTIONS=halt_on_error=1:abort_on_error=1:print_stacktrace=1")
endfunction()

strapdown_fuzzer(sensors_csv DEPENDS strapdown_linux)
strapdown_fuzzer(node_config DEPENDS node_config)
strapdown_fuzzer(calibration_store DEPENDS calibration_store)
strapdown_fuzzer(candump_log DEPENDS strapdown_linux)
strapdown_fuzzer(can_receive DEPENDS can_airspeed_input can_calibration_service can_node_services can_position_input can_publisher strapdown_sim)

# Regenerates the calibration_store seeds: calibration_store_seeds tests/fuzz/corpus/calibration_store
add_executable(calibration_store_seeds calibration_store_seeds.cpp)
target_include_directories(calibration_store_seeds PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(calibration_store_seeds PRIVATE calibration_store)
