# The wiring: the one place that constructs every queue and component and registers the tasks.
strapdown_library(node_topology DEPENDS set_reset_sequencer sensor_acquisition attitude_heading
                  accel_monitor cyclic_executive output_publisher geomagnetic_monitor calibration_store)
