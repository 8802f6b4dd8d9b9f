# Libraries: code the components (and the command line) call, but nothing the executive runs.
# One static library per folder: folder = library = file.
# Whole-file reads with a size limit (the config, DBCs): no path can make the node read forever.
strapdown_library(bounded_file)
strapdown_library(node_config DEPENDS tomlplusplus::tomlplusplus bounded_file)
strapdown_library(heading_math)
# The two attitude filters the AHRS was chosen between (components/ahrs).
strapdown_library(attitude_filters)
# The exponentially weighted least-squares line (attitude_heading's heading rate, the AHRS's snap):
# a template, header only.
add_library(slope_estimator INTERFACE)
target_link_libraries(slope_estimator INTERFACE strapdown_interfaces)
# "Gates quiet": inline rules, header only.
add_library(motion_gates INTERFACE)
target_link_libraries(motion_gates INTERFACE strapdown_interfaces node_config)
strapdown_library(geomagnetic_model DEPENDS ${GeographicLib_LIBRARIES})
target_include_directories(geomagnetic_model SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})

# Calibration (issue 3): the fits; the A/B-slot store they fill is a component.
strapdown_library(calibrator DEPENDS heading_math)

# CAN (issue 5): the generic codec, the tree's one DBC reader (tools/dbc_codegen generates the
# tables with it, `monitor` decodes by it), and the node's CAN profiles: tables generated from
# dbc/*.dbc into the build tree (issue 9).
strapdown_library(can_codec)
strapdown_library(dbc_reader DEPENDS can_codec bounded_file)
set(STRAPDOWN_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
set(_can_frame_headers)
strapdown_dbc_header(_can_frame_headers ${STRAPDOWN_GENERATED_DIR} ${PROJECT_SOURCE_DIR}/dbc/strapdown-canaerospace.dbc canaerospace)
strapdown_dbc_header(_can_frame_headers ${STRAPDOWN_GENERATED_DIR} ${PROJECT_SOURCE_DIR}/dbc/strapdown-canfix.dbc canfix)
add_custom_target(can_frame_tables DEPENDS ${_can_frame_headers})
strapdown_library(can_frames DEPENDS can_codec)
target_sources(can_frames PRIVATE ${_can_frame_headers})
target_include_directories(can_frames PUBLIC ${STRAPDOWN_GENERATED_DIR})
add_dependencies(can_frames can_frame_tables)

# The installer's compass swing (issue 12): the A-E fit, and the deviation card (text, and PNG and
# PDF through cairo).
strapdown_library(compass_swing)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# cairo's headers only: the library is opened with dlopen when a card is drawn (deviation_card.cpp
# says why), so it is not a link dependency of every strapdown process.
strapdown_library(deviation_card DEPENDS compass_swing ${CMAKE_DL_LIBS})
target_include_directories(deviation_card PRIVATE ${CAIRO_INCLUDE_DIRS})
