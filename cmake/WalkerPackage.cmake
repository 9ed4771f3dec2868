# Install layout and the Debian package (docs/daemon.md, "systemd and packaging").
#
# The layout is Debian's, fixed where the unit and the configuration name it: ExecStart runs
# /usr/bin/walkerd --config /etc/walkerd/walkerd.toml. `make package` builds the three programs
# and runs `cpack -G DEB` → build/walkerd_VERSION-1_ARCH.deb; tests/pkg/check_package.sh installs
# it into a scratch root and checks what follows.

# `cpack` and `ninja install` install what is built; they do not build the whole tree (tests,
# benchmarks) first. `make package` builds the three programs itself.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)

install(TARGETS walkerd walkerctl walkersim RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/walkerd.service DESTINATION /lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/walkerd.sysusers DESTINATION lib/sysusers.d
        RENAME walkerd.conf)
# fall.model_file = "fall_model.bin" is resolved from the configuration file's folder.
install(FILES ${PROJECT_SOURCE_DIR}/config/walkerd.toml ${PROJECT_SOURCE_DIR}/config/fall_model.bin
        DESTINATION /etc/walkerd)
install(FILES ${PROJECT_SOURCE_DIR}/config/walker.dbc DESTINATION share/walkerd)
# Prometheus (docs/metrics.md): the folder walkerd writes walkerd.prom into (made at boot from
# tmpfiles.d), a link to that file in node_exporter's default textfile directory, so that an
# installed prometheus-node-exporter exports walkerd's metrics with no step of the clinic's, and
# the alert rules for the clinic's Prometheus server.
install(FILES ${PROJECT_SOURCE_DIR}/systemd/walkerd.tmpfiles DESTINATION lib/tmpfiles.d
        RENAME walkerd.conf)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/packaging)
file(CREATE_LINK /run/walkerd-metrics/walkerd.prom ${CMAKE_BINARY_DIR}/packaging/walkerd.prom
     SYMBOLIC)
install(FILES ${CMAKE_BINARY_DIR}/packaging/walkerd.prom
        DESTINATION /var/lib/prometheus/node-exporter)
install(FILES ${PROJECT_SOURCE_DIR}/config/prometheus/walkerd.rules.yml
        DESTINATION share/walkerd/prometheus)
file(GLOB WALKER_DOCS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${WALKER_DOCS} DESTINATION share/doc/walkerd)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME walkerd)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # walkerd_0.1.0-1_amd64.deb
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(WALKER_PACKAGE_MAINTAINER "walkerd maintainers <maintainers@users.noreply.walkerd.example>"
    CACHE STRING "Maintainer field of the Debian package")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${WALKER_PACKAGE_MAINTAINER}")
# The extended description (CPack puts the summary line above it); Debian wants <= 80 columns.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "walkerd is the real-time controller daemon of an omnidirectional walking-\n\
rehabilitation robot. It predicts a patient's fall from a chest IMU (an LSTM\n\
with attention), predicts the patient's walking velocity (phase-space\n\
reconstruction) and drives the four omniwheels with a model predictive\n\
controller, so that robot and patient stay in step.\n\
.\n\
The package holds walkerd (a hardened systemd service: Type=notify with a\n\
watchdog), walkerctl (diagnostics and tools) and walkersim (a simulated walker\n\
behind the real wire protocols).")
# Library dependencies from the binaries (dpkg-shlibdeps), plus the maintainer scripts' adduser.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "can-utils")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/deb/conffiles ${PROJECT_SOURCE_DIR}/packaging/deb/postinst
    ${PROJECT_SOURCE_DIR}/packaging/deb/prerm ${PROJECT_SOURCE_DIR}/packaging/deb/postrm)
# Maintainer scripts 0755, conffiles 0644, whatever the checkout's modes are.
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
