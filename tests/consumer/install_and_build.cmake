# ctest install_consumer: installs this build into a scratch prefix, then builds and runs
# tests/consumer against it: with find_package(depthnav CONFIG) (everything, then COMPONENTS core
# view) and with pkg-config (depthnav-core, then depthnav), and imports the installed Python module
# (-DPYTHON=interpreter -DPYTHON_DIR=its install dir). A consumer of depthnav::core alone must
# link none of libfreenect, Cairo, cpp-httplib, Assimp or OpenSSL (ldd); the installed CLI loads
# at most 12 shared libraries to start, finds its plugins in lib/depthnav/, and without them says
# which component is missing.
# cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DCXX=... -P install_and_build.cmake
cmake_minimum_required(VERSION 3.25)
set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
set(components mesh_io live view render bench)
set(expected lib/libdepthnav_core.a include/depthnav/pipeline.hpp bin/depthnav
    lib/cmake/depthnav/depthnavConfig.cmake lib/pkgconfig/depthnav.pc lib/pkgconfig/depthnav-core.pc)
foreach(c ${components})
  list(APPEND expected lib/libdepthnav_${c}.a lib/depthnav/libdepthnav_${c}.so
       lib/pkgconfig/depthnav-${c}.pc)
endforeach()
foreach(f ${expected})
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install: ${prefix}/${f} is missing")
  endif()
endforeach()

# The shared libraries an executable loads (ldd), one name per item.
function(loaded_libraries exe out)
  run("ldd ${exe}" ldd ${exe})
  string(REGEX MATCHALL "[^ \t\n]+\\.so[^ \t\n]*[ \t]+=>" names "${last_output}")
  string(REGEX MATCHALL "\n[ \t]*/[^ \t\n]+ \\(" loader "${last_output}")  # ld-linux
  list(LENGTH loader n_loader)
  set(libs "")
  foreach(n ${names})
    string(REGEX REPLACE "[ \t]+=>$" "" n "${n}")
    list(APPEND libs ${n})
  endforeach()
  if(n_loader GREATER 0)
    list(APPEND libs ld-linux)
  endif()
  set(${out} "${libs}" PARENT_SCOPE)
endfunction()
# A consumer of depthnav::core links none of the components' heavy dependencies.
function(check_core_only exe)
  loaded_libraries(${exe} libs)
  foreach(lib ${libs})
    if(lib MATCHES "^lib(freenect|cairo|cpp-httplib|assimp|ssl|crypto|Recast)[.-]")
      message(FATAL_ERROR "${exe} (depthnav::core only) links ${lib}: ${libs}")
    endif()
  endforeach()
  list(LENGTH libs n)
  message(STATUS "${exe}: ${n} shared libraries: ${libs}")
endfunction()

# CMake package: everything (depthnav::depthnav), then COMPONENTS core view.
run("configure the consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/cmake
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${prefix})
run("build the consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/cmake)
run("run the consumer (CMake package)" ${WORK_DIR}/cmake/consumer)
message(STATUS "${last_output}")
run("configure the consumer (COMPONENTS core view)" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer
    -B ${WORK_DIR}/core -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX}
    -DCMAKE_PREFIX_PATH=${prefix} -DDEPTHNAV_COMPONENTS=core,view)
run("build the consumer (COMPONENTS core view)" ${CMAKE_COMMAND} --build ${WORK_DIR}/core)
run("run the consumer (depthnav::core)" ${WORK_DIR}/core/consumer)
message(STATUS "${last_output}")
check_core_only(${WORK_DIR}/core/consumer)
run("run the consumer (depthnav::view)" ${WORK_DIR}/core/consumer_view)
message(STATUS "${last_output}")
loaded_libraries(${WORK_DIR}/core/consumer_view libs)
if(NOT libs MATCHES "libcpp-httplib")
  message(FATAL_ERROR "consumer_view (depthnav::view) does not link cpp-httplib: ${libs}")
endif()
# An unknown component is an error of find_package.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/bad
                -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${prefix} -DDEPTHNAV_COMPONENTS=nope
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT "${out}${err}" MATCHES "unknown depthnav component nope")
  message(FATAL_ERROR "COMPONENTS nope: expected an error naming it (${rc}):\n${out}\n${err}")
endif()

# pkg-config: depthnav-core alone, then depthnav (everything).
set(ENV{PKG_CONFIG_PATH} ${prefix}/lib/pkgconfig)
foreach(pc depthnav-core depthnav)
  run("pkg-config ${pc}" pkg-config --cflags --libs ${pc})
  string(STRIP "${last_output}" flags)
  separate_arguments(flags UNIX_COMMAND "${flags}")
  run("compile with pkg-config ${pc}" ${CXX} -O1 ${SOURCE_DIR}/tests/consumer/consumer.cpp -o
      ${WORK_DIR}/consumer_${pc} ${flags})
  run("run the consumer (pkg-config ${pc})" ${WORK_DIR}/consumer_${pc})
  message(STATUS "${last_output}")
endforeach()
check_core_only(${WORK_DIR}/consumer_depthnav-core)

# The installed CLI: a small start (no component linked), its plugins found in lib/depthnav/.
set(cli ${prefix}/bin/depthnav)
loaded_libraries(${cli} libs)
list(LENGTH libs n)
if(n GREATER 12)
  message(FATAL_ERROR "${cli} loads ${n} shared libraries to start (at most 12): ${libs}")
endif()
check_core_only(${cli})
run("depthnav --version" ${cli} --version)
run("depthnav synth" ${cli} synth table -o ${WORK_DIR}/t.png)
run("depthnav build" ${cli} build ${WORK_DIR}/t.png -o ${WORK_DIR}/t.json -q)
run("depthnav render (the render plugin)" ${cli} render ${WORK_DIR}/t.json -o ${WORK_DIR}/t_cam.png)
if(NOT EXISTS ${WORK_DIR}/t_cam.png)
  message(FATAL_ERROR "depthnav render wrote no ${WORK_DIR}/t_cam.png")
endif()
run("depthnav view --html (the view plugin)" ${cli} view ${WORK_DIR}/t.json --html ${WORK_DIR}/t.html)
# Without its plugins: one line naming the component and where it was looked for, exit non-zero.
file(MAKE_DIRECTORY ${WORK_DIR}/lonely/bin)
file(COPY ${cli} DESTINATION ${WORK_DIR}/lonely/bin)
execute_process(COMMAND ${WORK_DIR}/lonely/bin/depthnav render ${WORK_DIR}/t.json -o
                        ${WORK_DIR}/lonely/cam.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "the render component is not installed: no libdepthnav_render.so in ${WORK_DIR}/lonely/bin")
  message(FATAL_ERROR "depthnav render without its plugin: expected an error naming the render component (${rc}):\n${out}\n${err}")
endif()
message(STATUS "without plugins: ${err}")

# The Python module, importable from the installed tree alone.
if(PYTHON)
  set(ENV{PYTHONPATH} ${prefix}/${PYTHON_DIR})
  run("import the installed Python module" ${PYTHON} -c
      "import depthnav, sys; f = depthnav.synth('table'); m = depthnav.build(f['depth'], f['intrinsics']); sys.exit(0 if depthnav.__file__.startswith('${prefix}') and len(m.polygons) > 0 else 1)")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
