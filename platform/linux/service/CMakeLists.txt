# The installable node (docs/service.md): `cmake --install` lays out the binary, the DBCs, the
# geomagnetic model, the configuration in /etc/strapdown and the systemd unit; `cpack -G DEB`
# builds a Debian package from the same rules.
include(GNUInstallDirs)

# The configuration as installed: the source tree's defaults with [paths] in the service's state
# directory (the unit's StateDirectory=strapdown).
set(STRAPDOWN_STATE_DIR /var/lib/strapdown)
file(READ ${PROJECT_SOURCE_DIR}/config/strapdown.toml _config)
string(REPLACE "calibration_file = \"strapdown-cal.bin\"" "calibration_file = \"${STRAPDOWN_STATE_DIR}/strapdown-cal.bin\""
       _config "${_config}")
string(REPLACE "can_log_file = \"strapdown-can.log\"" "can_log_file = \"${STRAPDOWN_STATE_DIR}/strapdown-can.log\""
       _config "${_config}")
if(NOT _config MATCHES "${STRAPDOWN_STATE_DIR}/strapdown-cal.bin" OR NOT _config MATCHES "${STRAPDOWN_STATE_DIR}/strapdown-can.log")
  message(FATAL_ERROR "config/strapdown.toml: [paths] defaults changed; update platform/linux/service/CMakeLists.txt")
endif()
# The service runs real time (the unit grants CAP_SYS_NICE and CAP_IPC_LOCK): on a loaded
# computer only SCHED_FIFO keeps every CAN parameter inside a consumer's 300 ms timeout
# (docs/can.md, vcan test phases B and C); a shell run of the source tree's file stays SCHED_OTHER.
string(REPLACE "fifo_priority = 0 " "fifo_priority = 50" _config "${_config}")
string(REPLACE "lock_memory = false" "lock_memory = true " _config "${_config}")
string(REPLACE "prefault_stack_kB = 0 " "prefault_stack_kB = 256" _config "${_config}")
if(NOT _config MATCHES "fifo_priority = 50" OR NOT _config MATCHES "lock_memory = true" OR NOT _config MATCHES "prefault_stack_kB = 256")
  message(FATAL_ERROR "config/strapdown.toml: [realtime] defaults changed; update platform/linux/service/CMakeLists.txt")
endif()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/strapdown.toml "${_config}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/strapdown.toml)

set(STRAPDOWN_BINDIR ${CMAKE_INSTALL_FULL_BINDIR})
configure_file(strapdown.service ${CMAKE_CURRENT_BINARY_DIR}/strapdown.service @ONLY)

# Debian keeps documentation compressed (gzip -9n: no name, no time stamp, so the package is
# reproducible); lintian checks it.
find_program(GZIP gzip REQUIRED)
set(_doc_gz ${CMAKE_CURRENT_BINARY_DIR}/strapdown.1.gz ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz)
add_custom_command(
  OUTPUT ${_doc_gz}
  COMMAND ${GZIP} -9n -c ${PROJECT_SOURCE_DIR}/docs/strapdown.1 > ${CMAKE_CURRENT_BINARY_DIR}/strapdown.1.gz
  COMMAND ${GZIP} -9n -c ${CMAKE_CURRENT_SOURCE_DIR}/changelog > ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
  DEPENDS ${PROJECT_SOURCE_DIR}/docs/strapdown.1 ${CMAKE_CURRENT_SOURCE_DIR}/changelog
  VERBATIM)
add_custom_target(service_docs ALL DEPENDS ${_doc_gz})

install(TARGETS strapdown RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/dbc/strapdown-canaerospace.dbc ${PROJECT_SOURCE_DIR}/dbc/strapdown-canfix.dbc
        DESTINATION ${CMAKE_INSTALL_DATADIR}/strapdown/dbc)
install(FILES ${STRAPDOWN_MAGNETIC_DIR}/wmm2025.wmm ${STRAPDOWN_MAGNETIC_DIR}/wmm2025.wmm.cof
        DESTINATION ${CMAKE_INSTALL_DATADIR}/strapdown/magnetic)
# /etc and /lib/systemd are absolute on Debian whatever the prefix (the unit must be where
# systemd looks); DESTDIR still applies, so a scratch-root install stays in the scratch root.
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strapdown.toml DESTINATION /etc/strapdown)
install(FILES strapdown.default DESTINATION /etc/default RENAME strapdown)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strapdown.service DESTINATION /lib/systemd/system)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strapdown.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES copyright ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
        ${PROJECT_SOURCE_DIR}/docs/service.md ${PROJECT_SOURCE_DIR}/docs/can.md ${PROJECT_SOURCE_DIR}/docs/calibration.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/strapdown)

# CPack: the Debian package. /etc files are conffiles (an upgrade keeps the user's edits).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME strapdown)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "strapdown developers <dev@strapdown.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "tilt-compensated strapdown compass and AHRS node for CAN")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "strapdown reads a three-axis magnetoresistive sensor with set/reset offset
 cancellation and a tilt sensor, corrects hard and soft iron, computes pitch,
 roll, magnetic and true heading, flags what cannot be trusted, and publishes
 CANaerospace or CAN-FIX frames on a SocketCAN interface.")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# dpkg-shlibdeps sees only linked libraries; cairo is opened with dlopen by the deviation card
# (libraries/deviation_card), so it is named here. CPack appends the libraries it found.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libcairo2")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_SOURCE_DIR}/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_WARN_ON_ABSOLUTE_INSTALL_DESTINATION OFF)
include(CPack)
