include(GoogleTest)

# Fuzzing (issue 6): the fuzz build holds the libFuzzer targets only; the other builds run the tests.
if(STRAPDOWN_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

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
strapdown_test(bounded_file DEPENDS bounded_file)
strapdown_test(set_reset_sequencer DEPENDS set_reset_sequencer sensor_acquisition strapdown_sim)
strapdown_test(sensor_acquisition DEPENDS sensor_acquisition strapdown_sim)
strapdown_test(attitude_heading DEPENDS attitude_heading heading_math)
strapdown_test(accel_monitor DEPENDS accel_monitor)
strapdown_test(output_publisher DEPENDS output_publisher)
strapdown_test(ahrs DEPENDS ahrs heading_math node_topology strapdown_sim)
add_dependencies(ahrs_test strapdown)  # AhrsReplay: simulate --gyro -> replay through the binary
strapdown_test(cyclic_executive DEPENDS cyclic_executive strapdown_sim)
strapdown_test(sensors_csv DEPENDS strapdown_linux)
strapdown_test(solution_csv_sink DEPENDS strapdown_linux)
strapdown_test(output_file DEPENDS strapdown_linux)
strapdown_test(tsc_timer DEPENDS strapdown_linux)
strapdown_test(error_budget DEPENDS strapdown_sim)
strapdown_test(trajectory DEPENDS strapdown_sim)
strapdown_test(sim_sensor_port DEPENDS strapdown_sim)
strapdown_test(end_to_end DEPENDS strapdown_interfaces)
add_dependencies(end_to_end_test strapdown)
strapdown_test(compass_only DEPENDS strapdown_interfaces)
add_dependencies(compass_only_test strapdown)
strapdown_test(command_line DEPENDS strapdown_linux)
add_dependencies(command_line_test strapdown)
# Replay's peak memory from a multi-GB pipe: measured on the plain build only (a sanitized
# binary's resident set is its shadow memory, not the program's).
# Flights from an independent generator (tests/independent_flight: a wind-frame flight model whose
# sensors come from the motion itself, coordinated turbulence, MEMS sensors) replayed through the
# real binary and scored against their own truth: the project's simulator is not the only judge.
add_test(NAME independent_flights
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/independent_flight/check.py $<TARGET_FILE:strapdown>
                 ${CMAKE_CURRENT_BINARY_DIR}/independent_flights)
set_tests_properties(independent_flights PROPERTIES LABELS "flight" TIMEOUT 900)
if(NOT STRAPDOWN_SANITIZE)
  strapdown_test(streaming_replay DEPENDS strapdown_interfaces)
  add_dependencies(streaming_replay_test strapdown)
endif()
strapdown_test(geomagnetic_model DEPENDS geomagnetic_model strapdown_linux)
add_dependencies(geomagnetic_model_test geomagnetic_models)
strapdown_test(geomagnetic_monitor DEPENDS geomagnetic_monitor node_topology strapdown_linux strapdown_sim)
add_dependencies(geomagnetic_monitor_test geomagnetic_models)
# The installer's compass swing (issue 12): the A-E fit (and a swing of the simulated node), the
# deviation card.
strapdown_test(compass_swing DEPENDS compass_swing motion_gates node_topology strapdown_sim strapdown_linux)
strapdown_test(deviation_card DEPENDS deviation_card)
strapdown_test(geomagnetic_end_to_end DEPENDS strapdown_interfaces)
add_dependencies(geomagnetic_end_to_end_test strapdown)

# The allocation test replaces malloc for the whole binary. AddressSanitizer replaces malloc
# itself, so under the sanitizers this one test is not built (the plain build runs it).
if(NOT STRAPDOWN_SANITIZE)
  add_executable(operational_loop_allocation_test operational_loop_allocation/operational_loop_allocation_test.cpp)
  target_include_directories(operational_loop_allocation_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(operational_loop_allocation_test PRIVATE strapdown_cli GTest::gtest GTest::gtest_main)
  add_dependencies(operational_loop_allocation_test geomagnetic_models)
  gtest_discover_tests(operational_loop_allocation_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
endif()

# Benchmarks (Google Benchmark). Not timed tests: ctest only checks they run; the figures go in
# docs/performance.md from a full run (tools/benchmarks.sh).
add_executable(pipeline_benchmark benchmarks/pipeline_benchmark.cpp)
target_include_directories(pipeline_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(pipeline_benchmark PRIVATE node_topology strapdown_sim strapdown_linux strapdown_cli benchmark::benchmark)
target_compile_definitions(pipeline_benchmark PRIVATE STRAPDOWN_MAGNETIC_DIR="${CMAKE_BINARY_DIR}/magnetic")
add_dependencies(pipeline_benchmark geomagnetic_models)
add_test(NAME pipeline_benchmark_runs COMMAND pipeline_benchmark --benchmark_min_time=0.001)
set_tests_properties(pipeline_benchmark_runs PROPERTIES LABELS "benchmark")

# AHRS (issue 10): one filter update per sample, both candidates.
add_executable(ahrs_benchmark benchmarks/ahrs_benchmark.cpp)
target_include_directories(ahrs_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ahrs_benchmark PRIVATE ahrs benchmark::benchmark)
add_test(NAME ahrs_benchmark_runs COMMAND ahrs_benchmark --benchmark_min_time=0.001)
set_tests_properties(ahrs_benchmark_runs PROPERTIES LABELS "benchmark")

# Calibration (issue 3): the store, the calibrator, the calibrate/calibration commands, the fit's speed.
strapdown_test(calibration_store DEPENDS calibration_store attitude_heading node_topology strapdown_linux strapdown_sim)
strapdown_test(calibrator DEPENDS calibrator heading_math attitude_heading sensor_acquisition set_reset_sequencer strapdown_sim)
strapdown_test(calibrate_command DEPENDS strapdown_interfaces)
add_dependencies(calibrate_command_test strapdown)
add_executable(calibration_benchmark benchmarks/calibration_benchmark.cpp)
target_include_directories(calibration_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(calibration_benchmark PRIVATE calibrator benchmark::benchmark)
add_test(NAME calibration_benchmark_runs COMMAND calibration_benchmark --benchmark_min_time=0.001)
set_tests_properties(calibration_benchmark_runs PROPERTIES LABELS "benchmark")

# CAN (issue 5): codec and DBC tables, publisher, node services, SocketCAN error paths, candump
# log files; the DBC files against python3-canmatrix; the real bus (label vcan) through
# tools/vcan-vm.sh, which boots a small VM with vcan0 where the host kernel has no CAN.
strapdown_test(can_codec DEPENDS can_codec strapdown_linux)
strapdown_test(dbc_reader DEPENDS dbc_reader)
strapdown_test(can_publisher DEPENDS can_publisher strapdown_sim)
strapdown_test(can_node_services DEPENDS can_node_services can_publisher strapdown_sim)
strapdown_test(socketcan_port DEPENDS strapdown_linux)
add_dependencies(socketcan_port_test strapdown)
strapdown_test(candump_log_port DEPENDS strapdown_linux strapdown_sim)
add_dependencies(candump_log_port_test strapdown)
strapdown_test(can_position_input DEPENDS can_position_input can_node_services can_publisher geomagnetic_monitor
               strapdown_linux strapdown_sim)
add_dependencies(can_position_input_test geomagnetic_models)
strapdown_test(can_airspeed_input DEPENDS can_airspeed_input node_topology strapdown_linux strapdown_sim)
strapdown_test(can_calibration_service DEPENDS can_calibration_service can_node_services can_publisher
               calibration_store attitude_heading strapdown_sim)
add_executable(can_table_dump can_dbc/can_table_dump.cpp)
target_link_libraries(can_table_dump PRIVATE can_frames)
add_test(NAME can_dbc_matches_canmatrix
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/can_dbc/check_dbc.py $<TARGET_FILE:can_table_dump>
                 ${PROJECT_SOURCE_DIR}/dbc)
set_tests_properties(can_dbc_matches_canmatrix PROPERTIES LABELS "unit" TIMEOUT 120)
# The node follows its DBC (issue 9): modified copies of dbc/*.dbc (a frame ID, a factor, an offset,
# a length changed; can_frames_from_dbc/modify_dbc.cmake), generated by tools/dbc_codegen like
# the real ones, and the publisher, node services and GPS input compiled against those tables.
set(_modified_dbc_dir ${CMAKE_CURRENT_BINARY_DIR}/modified_dbc)
add_custom_command(
  OUTPUT ${_modified_dbc_dir}/strapdown-canaerospace.dbc ${_modified_dbc_dir}/strapdown-canfix.dbc
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/dbc -DOUT_DIR=${_modified_dbc_dir}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/can_frames_from_dbc/modify_dbc.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/dbc/strapdown-canaerospace.dbc ${PROJECT_SOURCE_DIR}/dbc/strapdown-canfix.dbc
          ${CMAKE_CURRENT_SOURCE_DIR}/can_frames_from_dbc/modify_dbc.cmake
  COMMENT "Modifying copies of dbc/*.dbc for can_frames_from_dbc_test"
  VERBATIM)
set(_modified_headers)
strapdown_dbc_header(_modified_headers ${_modified_dbc_dir}/generated ${_modified_dbc_dir}/strapdown-canaerospace.dbc canaerospace)
strapdown_dbc_header(_modified_headers ${_modified_dbc_dir}/generated ${_modified_dbc_dir}/strapdown-canfix.dbc canfix)
add_executable(can_frames_from_dbc_test can_frames_from_dbc/can_frames_from_dbc_test.cpp ${_modified_headers}
               ${PROJECT_SOURCE_DIR}/libraries/can_frames/can_frames.cpp
               ${PROJECT_SOURCE_DIR}/components/can_publisher/can_publisher.cpp
               ${PROJECT_SOURCE_DIR}/components/can_node_services/can_node_services.cpp
               ${PROJECT_SOURCE_DIR}/components/can_position_input/can_position_input.cpp)
# The modified tables come first and are the only generated ones this binary sees (it links none
# of the libraries built from the real tables).
target_include_directories(can_frames_from_dbc_test BEFORE PRIVATE ${_modified_dbc_dir}/generated ${PROJECT_SOURCE_DIR})
target_link_libraries(can_frames_from_dbc_test PRIVATE can_codec GTest::gtest GTest::gtest_main)
gtest_discover_tests(can_frames_from_dbc_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")

add_library(alloc_counter SHARED can_bus/alloc_counter.cpp)
add_test(NAME can_bus_vcan
         COMMAND sh -c "mkdir -p '${CMAKE_BINARY_DIR}/can-results' && exec '${PROJECT_SOURCE_DIR}/tools/vcan-vm.sh' --out '${CMAKE_BINARY_DIR}/can-results' -- /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/can_bus/can_bus_vcan.py' --strapdown '$<TARGET_FILE:strapdown>' --alloc-lib '$<TARGET_FILE:alloc_counter>' --dbc-dir '${PROJECT_SOURCE_DIR}/dbc' --out '${CMAKE_BINARY_DIR}/can-results'"
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# One emulated guest at a time (RESOURCE_LOCK): two on a 2-core host starve each other and
# every timing check in both.
set_tests_properties(can_bus_vcan PROPERTIES LABELS "vcan" TIMEOUT 600 RESOURCE_LOCK qemu_guest)

# Soak and determinism (issue 6): a 24 h flight through the real executive; counts allocations,
# so like the allocation test it is not built under the sanitizers.
if(NOT STRAPDOWN_SANITIZE)
  strapdown_test(soak DEPENDS node_topology strapdown_sim strapdown_linux Threads::Threads LABELS soak)
endif()

# Fault injection through the ports (issue 6).
strapdown_test(fault_injection DEPENDS node_topology strapdown_sim strapdown_linux)

add_executable(geomagnetic_benchmark benchmarks/geomagnetic_benchmark.cpp)
target_include_directories(geomagnetic_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(geomagnetic_benchmark PRIVATE geomagnetic_model benchmark::benchmark)
target_compile_definitions(geomagnetic_benchmark PRIVATE STRAPDOWN_MAGNETIC_DIR="${CMAKE_BINARY_DIR}/magnetic")
add_dependencies(geomagnetic_benchmark geomagnetic_models)
add_test(NAME geomagnetic_benchmark_runs COMMAND geomagnetic_benchmark --benchmark_min_time=0.001)
set_tests_properties(geomagnetic_benchmark_runs PROPERTIES LABELS "benchmark")
strapdown_test(latency_probe DEPENDS latency_probe strapdown_sim)

# Running as a service (issue 14): the heartbeat task, the notify protocol against a real
# NOTIFY_SOCKET with the real binary, and the install layout / .deb / systemd unit.
strapdown_test(service_heartbeat DEPENDS service_heartbeat)
strapdown_test(service_notify DEPENDS strapdown_interfaces)
add_dependencies(service_notify_test strapdown)
add_test(NAME service_install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/service_install/service_install_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(service_install PROPERTIES LABELS "install" TIMEOUT 300)

# IIO sensors (issue 12) on a fake sysfs tree; the command-line cases run the binary.
strapdown_test(iio_buffer DEPENDS strapdown_linux)
strapdown_test(iio_sensor_port DEPENDS strapdown_linux sensor_acquisition)
add_dependencies(iio_sensor_port_test strapdown)
# The note's circuit (issue 12 item 2): the bridge ADC on a fake tree, the GPIO strap (libgpiod).
strapdown_test(bridge_sensor_port DEPENDS strapdown_linux set_reset_sequencer sensor_acquisition sensor_chain)
add_dependencies(bridge_sensor_port_test strapdown)
strapdown_test(gpio_strap DEPENDS strapdown_linux)
# The real hmc5883l and mpu6050 drivers on i2c-stub in the vcan guest (one boot for every check;
# downloads the guest kernel's package once for its modules). Label vcan: run with the VM tests.
add_test(NAME iio_vm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/iio_vm/run.sh ${CMAKE_BINARY_DIR}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(iio_vm PROPERTIES LABELS "vcan;iio_vm" TIMEOUT 600 RESOURCE_LOCK qemu_guest)
