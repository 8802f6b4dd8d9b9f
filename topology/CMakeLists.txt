# The wiring: the one place that constructs every queue and component and registers the tasks.
strapdown_library(node_topology DEPENDS set_reset_sequencer sensor_acquisition attitude_heading
                  accel_monitor ahrs cyclic_executive output_publisher geomagnetic_monitor calibration_store
                  can_publisher can_node_services can_position_input can_airspeed_input can_calibration_service latency_probe
                  service_heartbeat)

# The hardware chain alone, for the tools that record samples (header only).
add_library(sensor_chain INTERFACE)
target_include_directories(sensor_chain INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(sensor_chain INTERFACE set_reset_sequencer sensor_acquisition)
