add_library(strapdown_sim STATIC trajectory.cpp sim_sensor_port.cpp error_budget.cpp)
target_include_directories(strapdown_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(strapdown_sim PUBLIC strapdown_interfaces node_config heading_math)
