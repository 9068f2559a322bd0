# SPDX-License-Identifier: Apache-2.0
# Installs the library, its public headers and a find_package(rarm) config.
include(CMakePackageConfigHelpers)

install(TARGETS rarm EXPORT rarmTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/rarm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/rarm/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rarm)
install(EXPORT rarmTargets NAMESPACE rarm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rarm)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/rarmConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/rarmConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rarm)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rarmConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rarmConfig.cmake ${PROJECT_BINARY_DIR}/rarmConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rarm)
