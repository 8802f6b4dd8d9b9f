add_executable(figure_data figure_data.cpp)
target_include_directories(figure_data PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(figure_data PRIVATE attitude_heading strapdown_sim)
