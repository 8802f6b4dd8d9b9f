# Runnable components: each is a task of the cyclic executive (or a sink/consumer it calls),
# talks to the others only through interfaces/ queues and ports, and links only libraries.
strapdown_library(set_reset_sequencer DEPENDS node_config)
strapdown_library(sensor_acquisition DEPENDS node_config)
strapdown_library(attitude_heading DEPENDS node_config heading_math slope_estimator)
strapdown_library(accel_monitor DEPENDS node_config motion_gates)
strapdown_library(geomagnetic_monitor DEPENDS node_config geomagnetic_model motion_gates)
strapdown_library(output_publisher)
strapdown_library(service_heartbeat)
# AHRS (issue 10): the gyro-stabilised filter, after the compass chain's gates.
strapdown_library(ahrs DEPENDS node_config heading_math attitude_filters slope_estimator)

# Calibration (issue 3): the A/B-slot store; its swap is the node's first task.
strapdown_library(calibration_store DEPENDS ZLIB::ZLIB)

# CAN (issue 5): the frame publisher, the node services (the tables: libraries/can_frames).
strapdown_library(can_publisher DEPENDS can_frames)
strapdown_library(can_node_services DEPENDS can_frames)
strapdown_library(latency_probe)

# GPS/UTC position from the bus and calibration over CAN (issue 5, second part).
strapdown_library(can_position_input DEPENDS can_frames)
# True airspeed from the bus, for the AHRS's centripetal correction (issue 10).
strapdown_library(can_airspeed_input DEPENDS can_frames)
strapdown_library(can_calibration_service DEPENDS can_frames calibrator compass_swing node_config motion_gates Threads::Threads)
