# Libraries: code the components (and the command line) call, but nothing the executive runs.
# One static library per folder: folder = library = file.
strapdown_library(node_config DEPENDS tomlplusplus::tomlplusplus)
strapdown_library(heading_math)
# "Gates quiet": inline rules, header only.
add_library(motion_gates INTERFACE)
target_link_libraries(motion_gates INTERFACE strapdown_interfaces node_config)
strapdown_library(geomagnetic_model DEPENDS ${GeographicLib_LIBRARIES})
target_include_directories(geomagnetic_model SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})

# Calibration (issue 3): the fits; the A/B-slot store they fill is a component.
strapdown_library(calibrator DEPENDS heading_math)

# CAN (issue 5): the DBC tables and codec.
strapdown_library(can_codec)
