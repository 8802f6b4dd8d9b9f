add_library(strapdown_linux STATIC sensors_csv.cpp solution_csv_sink.cpp console_sink.cpp output_file.cpp)
target_include_directories(strapdown_linux PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(strapdown_linux PUBLIC strapdown_interfaces node_config)

add_library(strapdown_cli STATIC cli/simulate_command.cpp cli/replay_command.cpp cli/run_command.cpp cli/stop_signals.cpp
            cli/errbudget_command.cpp cli/common.cpp)
target_include_directories(strapdown_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(strapdown_cli PUBLIC strapdown_linux strapdown_sim node_topology sensor_chain CLI11::CLI11)

add_executable(strapdown cli/strapdown_main.cpp)
target_link_libraries(strapdown PRIVATE strapdown_cli)

# The geomagnetic model: its search path and the `declination` subcommand; the binary needs the
# model files built from data/geomagnetic (tools/wmm_to_geographiclib).
target_sources(strapdown_linux PRIVATE geomagnetic_files.cpp)
target_link_libraries(strapdown_linux PUBLIC geomagnetic_model)
target_sources(strapdown_cli PRIVATE cli/declination_command.cpp)
add_dependencies(strapdown geomagnetic_models)

# Calibration (issue 3): the store's file backend and the `calibrate` / `calibration` subcommands.
target_sources(strapdown_linux PRIVATE file_storage.cpp)
target_sources(strapdown_cli PRIVATE cli/calibrate_command.cpp cli/calibrate_can_client.cpp)
target_link_libraries(strapdown_cli PUBLIC calibrator calibration_store)

# CAN (issue 5): SocketCAN (libsocketcan for controller restart), candump log files, the DBC
# reader (libraries/dbc_reader), and the `monitor` subcommand; `run` publishes through can_publisher.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSOCKETCAN REQUIRED IMPORTED_TARGET libsocketcan)
target_sources(strapdown_linux PRIVATE socketcan_port.cpp candump_log_port.cpp)
target_link_libraries(strapdown_linux PUBLIC can_frames dbc_reader PkgConfig::LIBSOCKETCAN)
target_sources(strapdown_cli PRIVATE cli/monitor_command.cpp cli/can_options.cpp)
target_link_libraries(strapdown_cli PUBLIC can_publisher can_node_services can_position_input can_calibration_service)
# latency_probe and the rest of the CAN side come with node_topology, which wires them.
target_compile_definitions(strapdown_cli PRIVATE STRAPDOWN_DBC_DIR="${PROJECT_SOURCE_DIR}/dbc")
add_subdirectory(service)

# Running as a service (issue 14): systemd notify protocol, real-time scheduling and memory locking.
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
target_sources(strapdown_linux PRIVATE systemd_notifier.cpp realtime.cpp)
target_link_libraries(strapdown_linux PUBLIC PkgConfig::LIBSYSTEMD)

# Real sensors (issue 12): Linux IIO devices through sysfs, `strapdown iio list` and `strapdown record`.
target_sources(strapdown_linux PRIVATE iio_sensor_port/iio_sensor_port.cpp iio_buffer/iio_buffer.cpp)
target_sources(strapdown_cli PRIVATE cli/iio_command.cpp cli/real_sensors.cpp)
# The installer's compass swing (issue 12): `swing`, its fit and its deviation card (cairo).
target_sources(strapdown_cli PRIVATE cli/swing_command.cpp)
target_link_libraries(strapdown_cli PUBLIC compass_swing deviation_card)
# The note's own circuit (issue 12 item 2): MR bridges on an IIO ADC, the set/reset strap on a GPIO
# line through libgpiod (v1 API, Debian 12's 1.6), `run --sensors bridge:...`.
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)
target_sources(strapdown_linux PRIVATE gpio_strap/gpio_strap.cpp bridge_sensor_port/bridge_sensor_port.cpp)
target_link_libraries(strapdown_linux PUBLIC PkgConfig::LIBGPIOD)
