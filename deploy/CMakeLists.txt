# deploy/: the systemd units, configs, profiles, QoS profiles and URDF, for the build tree
# (what `nuno up` reads when run from build/bin) and for `cmake --install`.

set(NUNO_SYSTEMD_UNITS nuno-hal@.service nuno-perception@.service nuno-skills@.service nuno-learner@.service)
# The profile whose configs `cmake --install` puts in etc/nuno/nextage/ for robot instance nextage.
set(NUNO_INSTALL_PROFILE "sim" CACHE STRING "profile installed as the nextage robot's configs (sim or robot)")

# The build tree's units start build/bin's binaries (nuno up overrides NUNO_CONFIG_DIR).
set(NUNO_BUILD_UNIT_DIR "${CMAKE_BINARY_DIR}/deploy/systemd" PARENT_SCOPE)
set(NUNO_BIN_DIR "${NUNO_BINARY_BIN_DIR}")
set(NUNO_CONFIG_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/nuno")
foreach(unit IN LISTS NUNO_SYSTEMD_UNITS)
  configure_file(systemd/${unit}.in "${CMAKE_BINARY_DIR}/deploy/systemd/${unit}" @ONLY)
endforeach()
configure_file(systemd/nuno@.target "${CMAKE_BINARY_DIR}/deploy/systemd/nuno@.target" COPYONLY)

# The installed units are made at install time, so that `cmake --install build --prefix P`
# gets P's paths: binaries in P/bin, configs in P/etc/nuno/<robot>/ (/etc/nuno/ for P = /usr).
set(install_units "${CMAKE_BINARY_DIR}/deploy/systemd-install")
install(CODE "
  set(NUNO_BIN_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  set(NUNO_CONFIG_DIR \"\${CMAKE_INSTALL_PREFIX}/etc/nuno\")
  if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(NUNO_CONFIG_DIR /etc/nuno)
  endif()
  foreach(unit ${NUNO_SYSTEMD_UNITS})
    configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/\${unit}.in\" \"${install_units}/\${unit}\" @ONLY)
  endforeach()
  foreach(service hal perception skills)
    file(REAL_PATH \"${CMAKE_CURRENT_SOURCE_DIR}/profiles/${NUNO_INSTALL_PROFILE}/\${service}.conf\" config_file)
    configure_file(\"\${config_file}\" \"${install_units}/\${service}.conf\" COPYONLY)
    file(INSTALL DESTINATION \"\${NUNO_CONFIG_DIR}/nextage\" TYPE FILE FILES \"${install_units}/\${service}.conf\")
  endforeach()
")
list(TRANSFORM NUNO_SYSTEMD_UNITS PREPEND "${install_units}/" OUTPUT_VARIABLE installed_units)
install(FILES ${installed_units} systemd/nuno@.target DESTINATION "${CMAKE_INSTALL_LIBDIR}/systemd/system")

# share/nuno: what deploy_dir() finds next to an installed bin/ (the profiles keep their links).
install(DIRECTORY config dds profiles urdf DESTINATION "${CMAKE_INSTALL_DATADIR}/nuno")
