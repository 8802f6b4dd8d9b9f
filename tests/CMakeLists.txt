include(GoogleTest)

# One test binary per folder, named after what it tests: tests/<name>/<name>_test.cpp.
function(strapdown_test name)
  cmake_parse_arguments(ARG "" "" "DEPENDS;LABELS" ${ARGN})
  add_executable(${name}_test ${name}/${name}_test.cpp)
  target_link_libraries(${name}_test PRIVATE ${ARG_DEPENDS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name}_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name}_test PRIVATE
    STRAPDOWN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STRAPDOWN_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS};unit")
endfunction()

strapdown_test(spsc_queue DEPENDS strapdown_interfaces)
strapdown_test(node_config DEPENDS node_config)
strapdown_test(set_reset_sequencer DEPENDS set_reset_sequencer strapdown_sim)
strapdown_test(sensor_acquisition DEPENDS sensor_acquisition strapdown_sim)
strapdown_test(attitude_heading DEPENDS attitude_heading)
strapdown_test(accel_monitor DEPENDS accel_monitor)
strapdown_test(cyclic_executive DEPENDS cyclic_executive strapdown_sim)
strapdown_test(sensors_csv DEPENDS strapdown_linux)
strapdown_test(error_budget DEPENDS strapdown_sim)
strapdown_test(end_to_end DEPENDS strapdown_interfaces)
add_dependencies(end_to_end_test strapdown)
strapdown_test(command_line DEPENDS strapdown_linux)
add_dependencies(command_line_test strapdown)

# The allocation test replaces malloc for the whole binary; it gets no gtest_main of its own
# allocation-free guarantees to spoil, just the counter.
add_executable(operational_loop_allocation_test operational_loop_allocation/operational_loop_allocation_test.cpp)
target_link_libraries(operational_loop_allocation_test PRIVATE strapdown_cli GTest::gtest GTest::gtest_main)
gtest_discover_tests(operational_loop_allocation_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")

# Benchmarks (Google Benchmark). Not timed tests: ctest only checks they run; the figures go in
# docs/performance.md from a full run (tools/benchmarks.sh).
add_executable(pipeline_benchmark benchmarks/pipeline_benchmark.cpp)
target_include_directories(pipeline_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(pipeline_benchmark PRIVATE node_topology strapdown_sim strapdown_linux benchmark::benchmark)
add_test(NAME pipeline_benchmark_runs COMMAND pipeline_benchmark --benchmark_min_time=0.001)
set_tests_properties(pipeline_benchmark_runs PROPERTIES LABELS "benchmark")
