# ctest install_consumer: installs this build into a scratch prefix, then builds and runs
# tests/consumer against it twice: with find_package(depthnav CONFIG) and with pkg-config, and
# imports the installed Python module (-DPYTHON=interpreter -DPYTHON_DIR=its install dir).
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
foreach(f lib/libdepthnav.a include/depthnav/pipeline.hpp bin/depthnav
          lib/cmake/depthnav/depthnavConfig.cmake lib/pkgconfig/depthnav.pc)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install: ${prefix}/${f} is missing")
  endif()
endforeach()

# CMake package.
run("configure the consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/cmake
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${prefix})
run("build the consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/cmake)
run("run the consumer (CMake package)" ${WORK_DIR}/cmake/consumer)
message(STATUS "${last_output}")

# pkg-config.
set(ENV{PKG_CONFIG_PATH} ${prefix}/lib/pkgconfig)
run("pkg-config" pkg-config --cflags --libs depthnav)
string(STRIP "${last_output}" flags)
separate_arguments(flags UNIX_COMMAND "${flags}")
run("compile with pkg-config" ${CXX} -O1 ${SOURCE_DIR}/tests/consumer/consumer.cpp -o
    ${WORK_DIR}/consumer_pc ${flags})
run("run the consumer (pkg-config)" ${WORK_DIR}/consumer_pc)
message(STATUS "${last_output}")

# The Python module, importable from the installed tree alone.
if(PYTHON)
  set(ENV{PYTHONPATH} ${prefix}/${PYTHON_DIR})
  run("import the installed Python module" ${PYTHON} -c
      "import depthnav, sys; f = depthnav.synth('table'); m = depthnav.build(f['depth'], f['intrinsics']); sys.exit(0 if depthnav.__file__.startswith('${prefix}') and len(m.polygons) > 0 else 1)")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
