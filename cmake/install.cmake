# What `cmake --install` puts under a prefix, and the Debian package `cpack -G DEB` makes of it:
#   bin/skelpipe                              the command line
#   lib/<multiarch>/libskelpipe.so.0.1.0      skelpipe::core (and its .so.0 / .so links)
#   include/skelpipe/...                      the public headers
#   lib/<multiarch>/cmake/skelpipe/           skelpipe-config.cmake, -config-version.cmake, -targets*.cmake
#   share/doc/skelpipe/                       README, docs, the licence of the bundled walk
# A program then builds with
#   find_package(skelpipe 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE skelpipe::core)
# (tests/consumer/ is one, built against an installed tree by tests/scripts/test_install.py).
include(CMakePackageConfigHelpers)

set(skelpipe_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/skelpipe)
install(TARGETS skelpipe_core EXPORT skelpipe-targets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT development)
install(TARGETS skelpipe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/skelpipe DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT development)
install(EXPORT skelpipe-targets NAMESPACE skelpipe:: DESTINATION ${skelpipe_cmake_dir} COMPONENT development)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/skelpipe-config.cmake.in
                              ${PROJECT_BINARY_DIR}/skelpipe-config.cmake INSTALL_DESTINATION ${skelpipe_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/skelpipe-config-version.cmake
                                 COMPATIBILITY SameMinorVersion)  # 0.x: a minor version may break the API
install(FILES ${PROJECT_BINARY_DIR}/skelpipe-config.cmake ${PROJECT_BINARY_DIR}/skelpipe-config-version.cmake
        DESTINATION ${skelpipe_cmake_dir} COMPONENT development)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/fixtures/PAB_Walk/LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR}
        RENAME LICENSE.PAB_Walk COMPONENT runtime)

# One package, skelpipe_<version>_amd64.deb: binary, library, headers and CMake files. Depends is
# computed by dpkg-shlibdeps from what the binary and library link (libyaml-cpp0.7, libzip4,
# libopenmesh1, libtinygltf...), so it names exactly the Debian runtime libraries they need.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME skelpipe)
set(CPACK_PACKAGE_VENDOR "skelpipe")
set(CPACK_PACKAGE_CONTACT "skelpipe developers <skelpipe@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "glTF 2.0 skeleton-animation pipeline: resample, reduce, IK, validate, report")
set(CPACK_PACKAGE_INSTALL_DIRECTORY /usr)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${PROJECT_BINARY_DIR}/src)  # libskelpipe.so.0 is in the package
# Building against the headers needs GLM and Eigen (their types are in the API); running does not.
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libglm-dev, libeigen3-dev, cmake")
set(CPACK_PACKAGE_DESCRIPTION "Loads glTF skins and their animations, converts joint rotations to twists,
resamples with SLERP, reduces keys within a world-space bound, solves IK (foot
locking, reach, limits), poses skinned meshes, validates assets for CI and writes
HTML reports; every step a stage of a declarative YAML pipeline.")
set(CPACK_STRIP_FILES ON)  # as Debian ships binaries: the debug information stays in the build
include(CPack)
