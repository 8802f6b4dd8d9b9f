add_library(strapdown_interfaces INTERFACE)
target_include_directories(strapdown_interfaces INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(strapdown_interfaces INTERFACE Eigen3::Eigen)
