add_library(strapdown_linux STATIC sensors_csv.cpp solution_csv_sink.cpp console_sink.cpp output_file.cpp)
target_include_directories(strapdown_linux PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(strapdown_linux PUBLIC strapdown_interfaces node_config)

add_library(strapdown_cli STATIC cli/simulate_command.cpp cli/replay_command.cpp cli/run_command.cpp
            cli/errbudget_command.cpp cli/common.cpp)
target_include_directories(strapdown_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(strapdown_cli PUBLIC strapdown_linux strapdown_sim node_topology CLI11::CLI11)

add_executable(strapdown cli/strapdown_main.cpp)
target_link_libraries(strapdown PRIVATE strapdown_cli)
