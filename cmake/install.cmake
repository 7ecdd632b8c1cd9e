# depthnav's install: `cmake --install build [--prefix DIR]` (make install: /usr/local) puts
#   lib/libdepthnav_core.a and lib/libdepthnav_<component>.a (mesh_io, live, view, render, bench),
#   lib/depthnav/libdepthnav_<component>.so (the plugins the CLI loads), include/depthnav/*.hpp,
#   bin/depthnav,
#   lib/cmake/depthnav/ (find_package(depthnav CONFIG [COMPONENTS ...]) -> targets depthnav::core,
#     depthnav::<component>, and depthnav::depthnav, all of them),
#   lib/pkgconfig/depthnav-core.pc, depthnav-<component>.pc and depthnav.pc (all of them)
# in place. The libraries are static: the package finds their dependencies again for the consumer,
# each component only its own.
include(CMakePackageConfigHelpers)

set(DEPTHNAV_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/depthnav)
set_target_properties(depthnav PROPERTIES EXPORT_NAME depthnav)

set(DEPTHNAV_LIBRARY_TARGETS depthnav_core)
foreach(comp ${DEPTHNAV_COMPONENTS})
  list(APPEND DEPTHNAV_LIBRARY_TARGETS depthnav_${comp})
  install(TARGETS depthnav_${comp}_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/depthnav)
endforeach()
install(TARGETS ${DEPTHNAV_LIBRARY_TARGETS} depthnav EXPORT depthnavTargets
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

# pkg-config: one file per library (depthnav-core, depthnav-mesh_io, ...) and depthnav (all of
# them). A static library lists what it links against as public requirements, so that
# `pkg-config --libs depthnav-core` links without --static. Relocatable: the prefix is found from
# the .pc file's own place.
file(RELATIVE_PATH DEPTHNAV_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" DEPTHNAV_PC_TO_PREFIX "${DEPTHNAV_PC_TO_PREFIX}")
get_filename_component(DEPTHNAV_RECAST_LIBDIR ${RECAST_LIBRARY} DIRECTORY)
# name | description | Requires | Libs (besides -ldepthnav_<name>)
set(DEPTHNAV_PC_core "frames to navmeshes, search graphs and paths, JSON and the light formats|eigen3 libpng polyclipping liblzf|-L${DEPTHNAV_RECAST_LIBDIR} -lDetour -pthread")
set(DEPTHNAV_PC_mesh_io "triangle meshes in (Assimp)|depthnav-core assimp|")
set(DEPTHNAV_PC_live "a Kinect v1 (libfreenect)|depthnav-core libfreenect|-pthread")
set(DEPTHNAV_PC_view "the 3D page and its server (cpp-httplib)|depthnav-core cpp-httplib|-pthread")
set(DEPTHNAV_PC_render "PNG views of a navmesh (Cairo)|depthnav-core cairo|")
set(DEPTHNAV_PC_bench "depthnav bench and its Recast baseline|depthnav-core|-L${DEPTHNAV_RECAST_LIBDIR} -lRecast -lDetour")
foreach(lib core ${DEPTHNAV_COMPONENTS})
  string(REPLACE "|" ";" fields "${DEPTHNAV_PC_${lib}}")
  list(GET fields 0 DEPTHNAV_PC_DESCRIPTION)
  list(GET fields 1 DEPTHNAV_PC_REQUIRES)
  list(GET fields 2 DEPTHNAV_PC_LIBS)
  set(DEPTHNAV_PC_NAME depthnav-${lib})
  set(DEPTHNAV_PC_LIBS "-L\${libdir} -ldepthnav_${lib} ${DEPTHNAV_PC_LIBS}")
  configure_file(${PROJECT_SOURCE_DIR}/cmake/depthnav.pc.in ${PROJECT_BINARY_DIR}/depthnav-${lib}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/depthnav-${lib}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()
set(DEPTHNAV_PC_NAME depthnav)
set(DEPTHNAV_PC_DESCRIPTION "Navigation meshes and search graphs from depth frames, point clouds and meshes (every component)")
list(TRANSFORM DEPTHNAV_COMPONENTS PREPEND "depthnav-" OUTPUT_VARIABLE DEPTHNAV_PC_REQUIRES)
list(JOIN DEPTHNAV_PC_REQUIRES " " DEPTHNAV_PC_REQUIRES)
set(DEPTHNAV_PC_LIBS "")
configure_file(${PROJECT_SOURCE_DIR}/cmake/depthnav.pc.in ${PROJECT_BINARY_DIR}/depthnav.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/depthnav.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
