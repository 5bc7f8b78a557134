# Installation and Debian packages.
#   cmake --install build --prefix /usr [--component server|agent|tools]
#   scripts/package.sh   (cpack: paxsense-server, paxsense-agent and paxsense-tools .debs)
# Layout under the prefix: bin/ the three programs, share/paxsense/web the pages (the server's
# default web root when installed), share/paxsense/prometheus the alerting rules
# (packaging/prometheus), lib/systemd/system the units (packaging/systemd).
include(GNUInstallDirs)

install(TARGETS paxsense-agent RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT agent)
install(FILES ${PAXSENSE_ROOT}/packaging/systemd/paxsense-agent.service DESTINATION lib/systemd/system COMPONENT agent)
if(NOT PAXSENSE_AGENT_ONLY)
  install(TARGETS paxsense-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)
  install(DIRECTORY ${CMAKE_BINARY_DIR}/web/ DESTINATION ${CMAKE_INSTALL_DATADIR}/paxsense/web COMPONENT server
          PATTERN ".bundled" EXCLUDE)
  install(FILES ${PAXSENSE_ROOT}/packaging/systemd/paxsense-server.service ${PAXSENSE_ROOT}/packaging/systemd/paxsense-server-backup.service
                ${PAXSENSE_ROOT}/packaging/systemd/paxsense-server-backup.timer DESTINATION lib/systemd/system COMPONENT server)
  install(FILES ${PAXSENSE_ROOT}/packaging/prometheus/paxsense-alerts.yml DESTINATION ${CMAKE_INSTALL_DATADIR}/paxsense/prometheus COMPONENT server)
  install(TARGETS paxsense RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME paxsense)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "paxsense maintainers <paxsense@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "train car crowding from carbody vibration")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # Depends from the binaries' libraries (dpkg-shlibdeps)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)  # the Pi's agent from scripts/cross-arm64.sh's build
endif()
if(PAXSENSE_AGENT_ONLY)
  set(CPACK_COMPONENTS_ALL agent)
else()
  set(CPACK_COMPONENTS_ALL server agent tools)
endif()
set(CPACK_DEBIAN_SERVER_PACKAGE_NAME paxsense-server)
set(CPACK_DEBIAN_AGENT_PACKAGE_NAME paxsense-agent)
set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME paxsense-tools)
set(CPACK_COMPONENT_SERVER_DESCRIPTION "paxsense fleet server: summary ingest, estimates, REST API, feeds and web pages")
set(CPACK_COMPONENT_AGENT_DESCRIPTION "paxsense car agent: IMU sampling, ride summaries, store-and-forward upload")
set(CPACK_COMPONENT_TOOLS_DESCRIPTION "paxsense analysis CLI: simulate, psd, rides, summarize, estimate, calibrate")
# The services' user, made on install (packaging/debian/*/postinst).
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_EXTRA ${PAXSENSE_ROOT}/packaging/debian/server/postinst)
set(CPACK_DEBIAN_AGENT_PACKAGE_CONTROL_EXTRA ${PAXSENSE_ROOT}/packaging/debian/agent/postinst)
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_AGENT_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
