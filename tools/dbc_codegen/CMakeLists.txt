# dbc_codegen (issue 9): the codec's tables are generated from dbc/*.dbc at build time.
# Runs on the build machine, reads the DBC with the tree's one DBC reader (libraries/dbc_reader).
add_executable(dbc_codegen dbc_codegen.cpp)
target_include_directories(dbc_codegen PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(dbc_codegen PRIVATE dbc_reader)

# strapdown_dbc_header(<outputs_var> <out_dir> <dbc_file> <namespace>): generates
# <out_dir>/dbc/<dbc name with '-' -> '_'>.hpp from <dbc_file>, namespace strapdown::can::dbc::<namespace>,
# and appends the header's path to <outputs_var>.
function(strapdown_dbc_header outputs_var out_dir dbc_file ns)
  get_filename_component(stem ${dbc_file} NAME_WE)
  string(REPLACE "-" "_" stem ${stem})
  set(header ${out_dir}/dbc/${stem}.hpp)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}/dbc
    COMMAND dbc_codegen ${dbc_file} ${header} ${ns}
    DEPENDS dbc_codegen ${dbc_file}
    COMMENT "Generating the ${ns} CAN tables from ${dbc_file}"
    VERBATIM)
  set(${outputs_var} ${${outputs_var}} ${header} PARENT_SCOPE)
endfunction()
