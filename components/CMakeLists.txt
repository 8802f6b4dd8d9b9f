# One static library per component folder: folder = class = file.
function(strapdown_component name)
  cmake_parse_arguments(ARG "" "" "DEPENDS" ${ARGN})
  add_library(${name} STATIC ${name}/${name}.cpp)
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC strapdown_interfaces ${ARG_DEPENDS})
endfunction()

strapdown_component(node_config DEPENDS tomlplusplus::tomlplusplus)
strapdown_component(set_reset_sequencer DEPENDS node_config)
strapdown_component(sensor_acquisition DEPENDS node_config set_reset_sequencer)
strapdown_component(attitude_heading DEPENDS node_config sensor_acquisition)
strapdown_component(accel_monitor DEPENDS attitude_heading)
strapdown_component(geomagnetic_model DEPENDS ${GeographicLib_LIBRARIES})
target_include_directories(geomagnetic_model SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})
strapdown_component(geomagnetic_monitor DEPENDS node_config attitude_heading geomagnetic_model)
strapdown_component(cyclic_executive)
strapdown_component(output_publisher DEPENDS attitude_heading)
# AHRS (issue 10): the gyro-stabilised filter, after the compass chain's gates.
strapdown_component(ahrs DEPENDS attitude_heading)
target_sources(ahrs PRIVATE ahrs/ahrs_filters.cpp)
strapdown_component(node_topology DEPENDS set_reset_sequencer sensor_acquisition attitude_heading
                    accel_monitor ahrs cyclic_executive output_publisher geomagnetic_monitor)

# Calibration (issue 3): the A/B-slot store and the fits; the store's swap is the node's first task.
strapdown_component(calibration_store DEPENDS ZLIB::ZLIB)
strapdown_component(calibrator DEPENDS calibration_store)
target_link_libraries(node_topology PUBLIC calibration_store)

# CAN (issue 5): the DBC tables and codec, the frame publisher, the node services.
strapdown_component(can_codec)
strapdown_component(can_publisher DEPENDS can_codec)
strapdown_component(can_node_services DEPENDS can_publisher)

# GPS/UTC position from the bus and calibration over CAN (issue 5, second part).
strapdown_component(can_position_input DEPENDS can_codec)
strapdown_component(can_calibration_service DEPENDS can_codec calibrator calibration_store geomagnetic_monitor
                    Threads::Threads)
