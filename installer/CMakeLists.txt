# `cpack -G DEB` (from a build directory) makes a Debian package of the console. Its dependencies are the Debian 12
# runtime packages of the libraries scripts/install-deps.sh installs for building.
install(FILES ${PROJECT_SOURCE_DIR}/resources/sonopilot.desktop DESTINATION share/applications)
install(FILES ${PROJECT_SOURCE_DIR}/docs/configuration.md ${PROJECT_SOURCE_DIR}/docs/architecture.md
        DESTINATION share/doc/sonopilot)

set(CPACK_PACKAGE_NAME sonopilot)
set(CPACK_PACKAGE_VENDOR "Sonopilot")
set(CPACK_PACKAGE_CONTACT "Sonopilot developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_GENERATOR DEB)
include(CPack)
