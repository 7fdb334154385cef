# cmake --install build --prefix P, and the Debian package (cpack -G DEB in build/).
#
#   P/bin/                      roadprofile-estimator, roadprofile-calibrate, roadprofile-recorder,
#                               roadprofile (Python CLI)
#   P/share/roadprofile/config/ the example configs (the default config of the installed commands)
#   P/include/roadprofile/      the message types for C++ (header-only, from lcm-gen)
#   P/share/java/               roadprofile_lcmtypes.jar, for lcm-spy
#   P/lib/roadprofile/site/     the Python package, and LCM 1.5.3's runtime from its PyPI wheel
#                               (liblcm, lcm-logger, lcm-spy's jar, the lcm module): Debian has no
#                               LCM package, so the package carries the wheel's files, unmodified
#   P/lib/systemd/system/       the estimator and recorder units
include(GNUInstallDirs)

set(RP_SITE_DIR_REL ${CMAKE_INSTALL_LIBDIR}/roadprofile/site)
# The wheel's site-packages folder (lcm_DIR is <site>/lib/lcm/cmake).
get_filename_component(RP_LCM_SITE "${lcm_DIR}/../../.." ABSOLUTE)

# The C++ commands find liblcm in the site folder, wherever the prefix is.
set_target_properties(roadprofile-estimator roadprofile-calibrate roadprofile-recorder PROPERTIES
  INSTALL_RPATH "$ORIGIN/../${RP_SITE_DIR_REL}/lib")
install(TARGETS roadprofile-estimator roadprofile-calibrate roadprofile-recorder RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

configure_file(${PROJECT_SOURCE_DIR}/deploy/roadprofile.in ${CMAKE_BINARY_DIR}/deploy/roadprofile @ONLY)
install(PROGRAMS ${CMAKE_BINARY_DIR}/deploy/roadprofile DESTINATION ${CMAKE_INSTALL_BINDIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/roadprofile/config
        FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY ${CMAKE_BINARY_DIR}/lcmtypes/roadprofile/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/roadprofile
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${CMAKE_BINARY_DIR}/java/roadprofile_lcmtypes.jar DESTINATION ${CMAKE_INSTALL_DATADIR}/java)

# The Python package: its sources, the generated message types and the two compiled modules.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/roadprofile DESTINATION ${RP_SITE_DIR_REL}
        FILES_MATCHING PATTERN "*.py" PATTERN "_core*.so" PATTERN "_plant*.so" PATTERN "__pycache__" EXCLUDE)
# LCM's runtime, as the wheel lays it out (lcm_util finds bin/, lib/ and share/java/ beside the
# lcm module).
install(DIRECTORY ${RP_LCM_SITE}/lcm DESTINATION ${RP_SITE_DIR_REL} PATTERN "__pycache__" EXCLUDE)
install(PROGRAMS ${RP_LCM_SITE}/bin/lcm-logger ${RP_LCM_SITE}/bin/lcm-logplayer ${RP_LCM_SITE}/bin/lcm-spy DESTINATION ${RP_SITE_DIR_REL}/bin)
install(FILES ${RP_LCM_SITE}/lib/liblcm.so.1.5.3 ${RP_LCM_SITE}/lib/liblcm.so.1 DESTINATION ${RP_SITE_DIR_REL}/lib)
install(DIRECTORY ${RP_LCM_SITE}/share/java/ DESTINATION ${RP_SITE_DIR_REL}/share/java
        FILES_MATCHING PATTERN "*.jar" PATTERN "lcm-sources.jar" EXCLUDE)
install(FILES ${RP_LCM_SITE}/lcm-1.5.3.dist-info/licenses/COPYING DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME LCM-COPYING)

# The units name the installed paths, so they are written at install time, for the prefix of
# that install (cmake --install --prefix P, or /usr in the Debian package).
foreach(unit roadprofile-estimator roadprofile-recorder)
  install(CODE "
    set(RP_BIN_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
    set(RP_CONFIG_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/roadprofile/config\")
    set(RP_DOC_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}\")
    configure_file(\"${PROJECT_SOURCE_DIR}/deploy/systemd/${unit}.service.in\" \"${CMAKE_BINARY_DIR}/deploy/${unit}.service\" @ONLY)
    file(INSTALL \"${CMAKE_BINARY_DIR}/deploy/${unit}.service\" DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\")
  ")
endforeach()
# The kernel's socket receive buffer cap that LCM's multicast needs (systemd-sysctl reads it at boot).
install(FILES ${PROJECT_SOURCE_DIR}/deploy/sysctl/60-roadprofile-lcm.conf DESTINATION lib/sysctl.d)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/deployment.md ${PROJECT_SOURCE_DIR}/docs/calibration.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The Debian package: roadprofile_<version>_<arch>.deb, installed under /usr.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME roadprofile)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "roadprofile developers <roadprofile@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Real-time road profile from laser height sensors on a moving car")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# The C++ commands' libraries, found by dpkg-shlibdeps; the Python tools' from Debian.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3 (>= 3.11), python3-numpy, python3-scipy, python3-matplotlib, python3-tqdm")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "default-jre-headless")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/postinst ${PROJECT_SOURCE_DIR}/deploy/debian/prerm ${PROJECT_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)

# cmake --build build --target uninstall: removes every file the last install wrote (its
# install_manifest.txt), and the folders that leaves empty.
add_custom_target(uninstall COMMAND ${CMAKE_COMMAND} -DMANIFEST=${CMAKE_BINARY_DIR}/install_manifest.txt
                  -P ${PROJECT_SOURCE_DIR}/cmake/Uninstall.cmake)
