cmake_minimum_required(VERSION 3.25)
project(depthnav VERSION 0.1.0 LANGUAGES CXX)
include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DEPTHNAV_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(DEPTHNAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DEPTHNAV_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(DEPTHNAV_FUZZ "Build the libFuzzer targets (clang; make fuzz)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
# Debian's librecast-dev ships no CMake or pkg-config files: headers under recastnavigation/.
find_path(RECAST_INCLUDE_DIR recastnavigation/Recast.h REQUIRED)
find_library(RECAST_LIBRARY Recast REQUIRED)
find_library(DETOUR_LIBRARY Detour REQUIRED)
find_package(liblzf REQUIRED)  # PCD binary_compressed
find_package(PkgConfig REQUIRED)
pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET libfreenect)  # depthnav live
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # depthnav render
pkg_check_modules(POLYCLIPPING REQUIRED IMPORTED_TARGET polyclipping)  # the agent: Clipper
find_package(Threads REQUIRED)
find_package(assimp REQUIRED)  # OBJ / PLY meshes in
# depthnav view's HTTP server. Debian builds cpp-httplib as a library with TLS, zlib and brotli:
# its pkg-config flags keep our view of its classes the same as the library's.
# Only src/view/server.cpp (and test_view) include it, and only they get these flags.
pkg_check_modules(HTTPLIB REQUIRED cpp-httplib)
# three.js (r111, non-module builds) for depthnav view's page, read at run time (libjs-three).
set(DEPTHNAV_THREE_DIR "/usr/share/javascript/three" CACHE PATH
    "folder with three.min.js and examples/js/controls/OrbitControls.js")

# Warnings as errors on our own code only.
set(DEPTHNAV_WARNINGS -Wall -Wextra -Wpedantic -Werror)
if(DEPTHNAV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DEPTHNAV_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DEPTHNAV_SANITIZE)
  set(DEPTHNAV_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${DEPTHNAV_SAN_FLAGS})
  add_link_options(${DEPTHNAV_SAN_FLAGS})
endif()
# The clang sanitizer build (make build-asan) also builds and briefly runs the libFuzzer targets:
# only the parsers and the fuzz entry points carry coverage instrumentation (the rest of the suite
# runs at plain ASan speed).
set(DEPTHNAV_FUZZ_IN_SANITIZE OFF)
set(DEPTHNAV_FUZZ_COVERAGE "")
if(DEPTHNAV_SANITIZE AND NOT DEPTHNAV_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(DEPTHNAV_FUZZ_IN_SANITIZE ON)
  set(DEPTHNAV_FUZZ_COVERAGE -fsanitize=fuzzer-no-link)
endif()

# The library in components (README: Design). depthnav_core: frames to navmesh, graph, paths,
# JSON and the light formats (libpng, Eigen, Clipper, nlohmann-json, liblzf, Detour); none of
# libfreenect, Cairo, cpp-httplib, Assimp, OpenSSL or Recast. Each optional component is a static
# library of its own on top of core (depthnav::mesh_io, ::live, ::view, ::render, ::bench) and a
# plugin (MODULE libdepthnav_<component>.so) that the CLI loads with dlopen when a command needs
# it. depthnav (depthnav::depthnav) is all of them.
set(DEPTHNAV_COMPONENTS mesh_io live view render bench)
add_library(depthnav_core STATIC
  src/error.cpp
  src/io/atomic_file.cpp
  src/io/png_depth.cpp
  src/io/pgm_depth.cpp
  src/io/pose_text.cpp
  src/io/camera_json.cpp
  src/io/navmesh_json.cpp
  src/io/stats_json.cpp
  src/io/obj_out.cpp
  src/io/adjacency_text.cpp
  src/io/detour_navmesh.cpp
  src/io/graph_formats.cpp
  src/io/gltf_out.cpp
  src/io/datasets.cpp
  src/io/pcd.cpp
  src/io/load_input.cpp
  src/io/frame_range.cpp
  src/surface/filter.cpp
  src/surface/backproject.cpp
  src/surface/triangulate.cpp
  src/navmesh/geometry.cpp
  src/navmesh/unify.cpp
  src/navmesh/connect.cpp
  src/navmesh/up.cpp
  src/navmesh/regions.cpp
  src/navmesh/mesh_repair.cpp
  src/navmesh/partition.cpp
  src/planes/cells.cpp
  src/planes/grow.cpp
  src/planes/up.cpp
  src/planes/refine.cpp
  src/planes/loops.cpp
  src/planes/polygons.cpp
  src/planes/partition_navmesh.cpp
  src/fusion/plane_map.cpp
  src/fusion/map_surfaces.cpp
  src/fusion/map_navmesh.cpp
  src/fusion/sequence.cpp
  src/fusion/convert.cpp
  src/planes/frame_builder.cpp
  src/agent/agent.cpp
  src/agent/raster.cpp
  src/heightfield/rasterize.cpp
  src/heightfield/open_spans.cpp
  src/heightfield/regions.cpp
  src/heightfield/outlines.cpp
  src/heightfield/detail.cpp
  src/heightfield/build.cpp
  src/graph/search_graph.cpp
  src/path/locate.cpp
  src/path/astar.cpp
  src/path/path_json.cpp
  src/synth/scenes.cpp
  src/fusion/track.cpp
  src/options.cpp
  src/pipeline.cpp
  src/build_input.cpp
)
target_link_libraries(depthnav_core PUBLIC Eigen3::Eigen ${DETOUR_LIBRARY}
                                    PRIVATE PNG::PNG nlohmann_json::nlohmann_json liblzf::liblzf
                                            PkgConfig::POLYCLIPPING Threads::Threads)
add_library(depthnav_mesh_io STATIC src/io/mesh_in.cpp)  # OBJ, PLY, STL, ... in (Assimp)
target_link_libraries(depthnav_mesh_io PRIVATE assimp::assimp)
add_library(depthnav_live STATIC src/live/kinect.cpp)  # a Kinect v1 (libfreenect)
target_link_libraries(depthnav_live PRIVATE PkgConfig::FREENECT Threads::Threads)
add_library(depthnav_render STATIC src/render/render.cpp)  # PNG views of a navmesh (Cairo)
target_link_libraries(depthnav_render PRIVATE PkgConfig::CAIRO)
add_library(depthnav_view STATIC src/view/page.cpp src/view/server.cpp)  # the 3D page (cpp-httplib)
target_link_libraries(depthnav_view PRIVATE nlohmann_json::nlohmann_json ${HTTPLIB_LINK_LIBRARIES}
                                            Threads::Threads)
add_library(depthnav_bench STATIC  # depthnav bench: the Recast baseline, the floor fit, fusion
  src/bench/recast_baseline.cpp
  src/bench/bench.cpp
  src/bench/thesis.cpp
  src/bench/floor_fit.cpp
  src/bench/fusion_bench.cpp
  src/bench/fusion_setup.cpp
)
target_link_libraries(depthnav_bench PUBLIC ${RECAST_LIBRARY} ${DETOUR_LIBRARY}
                                     PRIVATE nlohmann_json::nlohmann_json Threads::Threads
                                             ${CMAKE_DL_LIBS})
foreach(lib core ${DEPTHNAV_COMPONENTS})
  set(t depthnav_${lib})
  if(NOT lib STREQUAL "core")
    target_link_libraries(${t} PUBLIC depthnav_core)
  endif()
  target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_include_directories(${t} SYSTEM PRIVATE ${RECAST_INCLUDE_DIR})
  target_compile_features(${t} PUBLIC cxx_std_20)
  target_compile_options(${t} PRIVATE ${DEPTHNAV_WARNINGS})
  # Linked into the plugins and the Python module.
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${lib})
endforeach()
add_library(depthnav INTERFACE)  # the umbrella: core and every component
target_link_libraries(depthnav INTERFACE depthnav_core depthnav_mesh_io depthnav_live
                                         depthnav_view depthnav_render depthnav_bench)
# The view page (HTML, script, style) embedded into the library at build time.
set(DEPTHNAV_VIEW_ASSETS
    kViewHtml=${CMAKE_CURRENT_SOURCE_DIR}/src/view/assets/view.html
    kViewJs=${CMAKE_CURRENT_SOURCE_DIR}/src/view/assets/view.js
    kViewCss=${CMAKE_CURRENT_SOURCE_DIR}/src/view/assets/view.css)
set(DEPTHNAV_VIEW_ASSET_FILES ${DEPTHNAV_VIEW_ASSETS})
list(TRANSFORM DEPTHNAV_VIEW_ASSET_FILES REPLACE "^[A-Za-z]+=" "")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/view_assets.hpp
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${DEPTHNAV_VIEW_ASSETS}"
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/view_assets.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${DEPTHNAV_VIEW_ASSET_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
  COMMENT "Embedding the view page" VERBATIM)
target_sources(depthnav_view PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/view_assets.hpp)
set_source_files_properties(src/view/page.cpp PROPERTIES
  INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMPILE_DEFINITIONS DEPTHNAV_THREE_DIR="${DEPTHNAV_THREE_DIR}")
set_source_files_properties(src/view/server.cpp PROPERTIES COMPILE_OPTIONS "${HTTPLIB_CFLAGS_OTHER}")
# Where bench --fusion looks for the Open3D plugin once installed (lib/depthnav or <libdir>/depthnav).
set_source_files_properties(src/bench/fusion_setup.cpp PROPERTIES
  COMPILE_DEFINITIONS DEPTHNAV_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}")
if(DEPTHNAV_FUZZ_COVERAGE)  # the parsers the fuzz targets drive
  foreach(lib core mesh_io)
    get_target_property(DEPTHNAV_IO_SOURCES depthnav_${lib} SOURCES)
    list(FILTER DEPTHNAV_IO_SOURCES INCLUDE REGEX "^src/io/")
    set_property(SOURCE ${DEPTHNAV_IO_SOURCES} APPEND PROPERTY COMPILE_OPTIONS ${DEPTHNAV_FUZZ_COVERAGE})
  endforeach()
endif()

# The plugins: libdepthnav_<component>.so beside the CLI (installed in lib/depthnav/), each the
# component and the core it needs, exporting one function (src/plugins/plugin_api.hpp) and
# nothing else of the static libraries in it.
foreach(comp ${DEPTHNAV_COMPONENTS})
  add_library(depthnav_${comp}_plugin MODULE src/plugins/${comp}_plugin.cpp)
  target_link_libraries(depthnav_${comp}_plugin PRIVATE depthnav_${comp})
  target_include_directories(depthnav_${comp}_plugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(depthnav_${comp}_plugin PRIVATE ${DEPTHNAV_WARNINGS})
  target_link_options(depthnav_${comp}_plugin PRIVATE -Wl,--exclude-libs,ALL)
  set_target_properties(depthnav_${comp}_plugin PROPERTIES OUTPUT_NAME depthnav_${comp}
                        LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endforeach()

# The CLI links core only; a command that needs a component loads its plugin
# (tools/depthnav/components.cpp).
add_executable(depthnav_cli
  tools/depthnav/main.cpp
  tools/depthnav/common.cpp
  tools/depthnav/build_options.cpp
  tools/depthnav/build_report.cpp
  tools/depthnav/build.cpp
  tools/depthnav/fuse.cpp
  tools/depthnav/synth.cpp
  tools/depthnav/demo.cpp
  tools/depthnav/path.cpp
  tools/depthnav/bench.cpp
  tools/depthnav/live.cpp
  tools/depthnav/convert.cpp
  tools/depthnav/render.cpp
  tools/depthnav/view.cpp
  tools/depthnav/validate.cpp
  tools/depthnav/option_table.cpp
  tools/depthnav/components.cpp)
set_target_properties(depthnav_cli PROPERTIES OUTPUT_NAME depthnav)
target_link_libraries(depthnav_cli PRIVATE depthnav_core CLI11::CLI11 nlohmann_json::nlohmann_json
                                           ${CMAKE_DL_LIBS})
target_include_directories(depthnav_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(depthnav_cli PRIVATE ${DEPTHNAV_WARNINGS})
# fakenect's libfreenect (libfreenect-bin), which depthnav bench --live loads before the live
# plugin to replay a recording in-process.
find_file(DEPTHNAV_FAKENECT_LIBRARY NAMES libfreenect.so.0.5 libfreenect.so
          PATHS ${FREENECT_LIBRARY_DIRS} ${FREENECT_LIBDIR} PATH_SUFFIXES fakenect NO_DEFAULT_PATH)
if(NOT DEPTHNAV_FAKENECT_LIBRARY)
  set(DEPTHNAV_FAKENECT_LIBRARY "")
endif()
target_compile_definitions(depthnav_cli PRIVATE CMAKE_INSTALL_LIBDIR_NAME="${CMAKE_INSTALL_LIBDIR}"
                                                DEPTHNAV_FAKENECT_LIBRARY="${DEPTHNAV_FAKENECT_LIBRARY}")
foreach(comp ${DEPTHNAV_COMPONENTS})
  add_dependencies(depthnav_cli depthnav_${comp}_plugin)
endforeach()

# The Open3D baseline of depthnav bench --fusion (TSDF fusion + marching cubes; Debian's
# libopen3d-dev): its own static library, never linked into libdepthnav. Not in sanitizer or fuzz
# builds: Debian's libOpen3D is not built with ASan, and the baseline is only timed in release.
option(DEPTHNAV_WITH_OPEN3D "Build the Open3D TSDF baseline (depthnav_open3d) when Open3D is found" ON)
if(DEPTHNAV_WITH_OPEN3D AND NOT DEPTHNAV_SANITIZE AND NOT DEPTHNAV_FUZZ)
  find_package(Open3D CONFIG QUIET)
  if(Open3D_FOUND)
    message(STATUS "depthnav: Open3D ${Open3D_VERSION} found: building depthnav_open3d")
    add_library(depthnav_open3d STATIC src/bench/open3d_tsdf.cpp)
    target_include_directories(depthnav_open3d PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
    # Open3D's imported target gives /usr/include, which CMake already treats as SYSTEM; said
    # again so that its headers' warnings never fail -Werror wherever it is installed.
    target_include_directories(depthnav_open3d SYSTEM PRIVATE ${Open3D_INCLUDE_DIRS})
    target_link_libraries(depthnav_open3d PUBLIC depthnav_core PRIVATE Open3D::Open3D)
    target_compile_definitions(depthnav_open3d PUBLIC DEPTHNAV_HAVE_OPEN3D=1)
    target_compile_options(depthnav_open3d PRIVATE ${DEPTHNAV_WARNINGS})
    # The plugin depthnav bench --fusion loads at run time (next to the CLI, or installed in
    # lib/depthnav/), so that the CLI does not link Open3D.
    set_target_properties(depthnav_open3d PROPERTIES POSITION_INDEPENDENT_CODE ON)
    add_library(depthnav_open3d_plugin MODULE src/bench/open3d_plugin.cpp)
    target_link_libraries(depthnav_open3d_plugin PRIVATE depthnav_open3d)
    target_compile_options(depthnav_open3d_plugin PRIVATE ${DEPTHNAV_WARNINGS})
    set_target_properties(depthnav_open3d_plugin PROPERTIES OUTPUT_NAME depthnav_open3d
                          LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
    add_dependencies(depthnav_cli depthnav_open3d_plugin)
    install(TARGETS depthnav_open3d_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/depthnav)
  else()
    message(STATUS "depthnav: Open3D not found (libopen3d-dev): no depthnav_open3d")
  endif()
endif()

# The Python module (python/; installed with the rest).
option(DEPTHNAV_BUILD_PYTHON "Build the Python module (pybind11)" ON)
if(DEPTHNAV_BUILD_PYTHON)
  enable_testing()
  add_subdirectory(python)
endif()

# Install: library, public headers, CLI, a CMake package (find_package(depthnav CONFIG), target
# depthnav::depthnav) and a pkg-config file (cmake/install.cmake).
include(cmake/install.cmake)

if(DEPTHNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEPTHNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# libFuzzer targets, one per parser (tests/fuzz/fuzz_targets.hpp). `make fuzz` (DEPTHNAV_FUZZ: every
# source instrumented for coverage) runs each for minutes; the clang sanitizer build of `make test`
# links them too, with the parsers (src/io) instrumented, and ctest runs each for
# DEPTHNAV_FUZZ_SMOKE_SECONDS on its corpus (tests fuzz_<target>), so that they cannot rot.
set(DEPTHNAV_FUZZ_TARGETS png_depth pcd obj_mesh ply_mesh tum_lists fakenect_dump navmesh_json
                          pgm_depth pose_text intrinsics_txt threedmatch_folder)
if(DEPTHNAV_FUZZ OR DEPTHNAV_FUZZ_IN_SANITIZE)
  foreach(target ${DEPTHNAV_FUZZ_TARGETS})
    add_executable(fuzz_${target} tests/fuzz/fuzz_main.cpp tests/fuzz/fuzz_targets.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE FUZZ_TARGET=${target})
    target_link_libraries(fuzz_${target} PRIVATE depthnav_core depthnav_mesh_io)
    target_compile_options(fuzz_${target} PRIVATE ${DEPTHNAV_WARNINGS} ${DEPTHNAV_FUZZ_COVERAGE})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
if(DEPTHNAV_FUZZ_IN_SANITIZE AND DEPTHNAV_BUILD_TESTS)
  set(DEPTHNAV_FUZZ_SMOKE_SECONDS 3 CACHE STRING "seconds per fuzz target in ctest (sanitizer build)")
  foreach(target ${DEPTHNAV_FUZZ_TARGETS})
    # New inputs go to the build tree, never to the seeds in the source tree.
    set(dir ${PROJECT_BINARY_DIR}/fuzz/${target})
    file(MAKE_DIRECTORY ${dir}/corpus ${dir}/crashes)
    add_test(NAME fuzz_${target}
             COMMAND fuzz_${target} -max_total_time=${DEPTHNAV_FUZZ_SMOKE_SECONDS} -max_len=65536
                     -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix=${dir}/crashes/
                     ${dir}/corpus ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${target})
    set_tests_properties(fuzz_${target} PROPERTIES TIMEOUT 120
      ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")
  endforeach()
endif()
