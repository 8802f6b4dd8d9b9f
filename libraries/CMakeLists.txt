# Libraries: code the components and the command line call, not tasks the executive runs.

# The tree's one DBC reader: tools/dbc_codegen generates the tables with it, `monitor` decodes by it.
add_library(dbc_reader STATIC dbc_reader/dbc_reader.cpp)
target_include_directories(dbc_reader PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dbc_reader PUBLIC strapdown_interfaces can_codec)

# The node's CAN profiles: tables generated from dbc/*.dbc into the build tree (issue 9).
set(STRAPDOWN_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
set(_can_frame_headers)
strapdown_dbc_header(_can_frame_headers ${STRAPDOWN_GENERATED_DIR} ${PROJECT_SOURCE_DIR}/dbc/strapdown-canaerospace.dbc canaerospace)
strapdown_dbc_header(_can_frame_headers ${STRAPDOWN_GENERATED_DIR} ${PROJECT_SOURCE_DIR}/dbc/strapdown-canfix.dbc canfix)
add_custom_target(can_frame_tables DEPENDS ${_can_frame_headers})
add_library(can_frames STATIC can_frames/can_frames.cpp ${_can_frame_headers})
target_include_directories(can_frames PUBLIC ${PROJECT_SOURCE_DIR} ${STRAPDOWN_GENERATED_DIR})
target_link_libraries(can_frames PUBLIC can_codec)
add_dependencies(can_frames can_frame_tables)
