add_executable(figure_data figure_data.cpp)
target_include_directories(figure_data PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(figure_data PRIVATE attitude_heading heading_math calibrator sensor_chain strapdown_sim)

# The AHRS filter comparison and figure data (components/ahrs/README.md).
add_executable(ahrs_data ahrs_data.cpp)
target_include_directories(ahrs_data PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ahrs_data PRIVATE node_topology strapdown_sim strapdown_linux)
add_dependencies(ahrs_data geomagnetic_models)
