# depthnav's install: `cmake --install build [--prefix DIR]` (make install: /usr/local) puts
#   lib/libdepthnav.a, include/depthnav/*.hpp, bin/depthnav,
#   lib/cmake/depthnav/ (find_package(depthnav CONFIG) -> target depthnav::depthnav),
#   lib/pkgconfig/depthnav.pc (pkg-config --cflags --libs depthnav)
# in place. libdepthnav is static: the package finds its dependencies again for the consumer.
include(CMakePackageConfigHelpers)

set(DEPTHNAV_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/depthnav)
set_target_properties(depthnav PROPERTIES EXPORT_NAME depthnav)

install(TARGETS depthnav EXPORT depthnavTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS depthnav_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/depthnav
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(EXPORT depthnavTargets NAMESPACE depthnav:: DESTINATION ${DEPTHNAV_CMAKE_INSTALL_DIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/depthnavConfig.cmake.in
  ${PROJECT_BINARY_DIR}/depthnavConfig.cmake INSTALL_DESTINATION ${DEPTHNAV_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/depthnavConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/depthnavConfig.cmake
              ${PROJECT_BINARY_DIR}/depthnavConfigVersion.cmake
        DESTINATION ${DEPTHNAV_CMAKE_INSTALL_DIR})

# pkg-config: a static library lists what it links against as public requirements, so that
# `pkg-config --libs depthnav` links without --static.
# Relocatable: the prefix is found from the .pc file's own place.
file(RELATIVE_PATH DEPTHNAV_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" DEPTHNAV_PC_TO_PREFIX "${DEPTHNAV_PC_TO_PREFIX}")
get_filename_component(DEPTHNAV_RECAST_LIBDIR ${RECAST_LIBRARY} DIRECTORY)
configure_file(${PROJECT_SOURCE_DIR}/cmake/depthnav.pc.in ${PROJECT_BINARY_DIR}/depthnav.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/depthnav.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
