# wmm_to_geographiclib: converts NOAA's WMM coefficient file (data/geomagnetic/WMM2025.COF)
# into GeographicLib's magnetic model files, so the WMM we use is carried in this repository
# rather than taken from whatever GeographicLib data happens to be installed.
#
# Outputs ${CMAKE_BINARY_DIR}/magnetic/wmm2025.wmm and wmm2025.wmm.cof.  Point
# GeographicLib at them with GEOGRAPHICLIB_MAGNETIC_PATH=${CMAKE_BINARY_DIR}/magnetic or
# by passing that directory as the path argument of GeographicLib::MagneticModel.

add_executable(wmm_to_geographiclib wmm_to_geographiclib.cpp)
target_compile_features(wmm_to_geographiclib PRIVATE cxx_std_20)

set(STRAPDOWN_MAGNETIC_DIR ${CMAKE_BINARY_DIR}/magnetic)
set(STRAPDOWN_MAGNETIC_DIR ${STRAPDOWN_MAGNETIC_DIR} PARENT_SCOPE)
set(_wmm_cof_input ${PROJECT_SOURCE_DIR}/data/geomagnetic/WMM2025.COF)
set(_wmm_outputs
  ${STRAPDOWN_MAGNETIC_DIR}/wmm2025.wmm
  ${STRAPDOWN_MAGNETIC_DIR}/wmm2025.wmm.cof)

add_custom_command(
  OUTPUT ${_wmm_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${STRAPDOWN_MAGNETIC_DIR}
  COMMAND wmm_to_geographiclib ${_wmm_cof_input} ${STRAPDOWN_MAGNETIC_DIR} wmm2025
  DEPENDS wmm_to_geographiclib ${_wmm_cof_input}
  COMMENT "Generating GeographicLib magnetic model wmm2025 from data/geomagnetic/WMM2025.COF"
  VERBATIM)

add_custom_target(geomagnetic_models ALL DEPENDS ${_wmm_outputs})
