# `cmake --install BUILD --prefix P`: the comanip program, the studies and plot
# scripts (P/share/comanip/studies, where the installed program looks first),
# the headers, the library and an exported CMake package, so that a project can
#   find_package(comanip CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE comanip::comanip)
# The Python module installs itself (python/CMakeLists.txt). tests/install/
# checks all of it against a temporary prefix.
include(CMakePackageConfigHelpers)
set(COMANIP_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/comanip)

install(TARGETS comanip_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/studies/ DESTINATION ${CMAKE_INSTALL_DATADIR}/comanip/studies
        PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/comanip DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/generated/comanip/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/comanip)
install(TARGETS comanip comanip_mpfi EXPORT comanipTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT comanipTargets NAMESPACE comanip:: DESTINATION ${COMANIP_CMAKE_INSTALL_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/comanipConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/comanipConfig.cmake
                              INSTALL_DESTINATION ${COMANIP_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/comanipConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/comanipConfig.cmake ${PROJECT_BINARY_DIR}/cmake/comanipConfigVersion.cmake
        DESTINATION ${COMANIP_CMAKE_INSTALL_DIR})
