# The Python module `depthnav` (pybind11): a thin wrapper of the public C++ API.
# Debian 12: pybind11-dev, python3-dev, python3-numpy (python3-pytest for the tests).

# The interpreter users get on Debian is /usr/bin/python3 (a pyenv or venv python3 earlier on
# PATH usually lacks numpy); prefer it unless one was named (-DPython3_EXECUTABLE=...).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.8 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
set(PYBIND11_FINDPYTHON ON)  # pybind11 uses the Python3 found above
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(depthnav_python MODULE depthnav_module.cpp convert.cpp fusion_bindings.cpp)
set_target_properties(depthnav_python PROPERTIES
  OUTPUT_NAME depthnav
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/module)
# The bench component for the floor fit (floor.hpp) only; --as-needed keeps its Recast out of the
# module's dependencies when nothing of it is linked in.
target_link_libraries(depthnav_python PRIVATE depthnav_core depthnav_bench)
target_link_options(depthnav_python PRIVATE -Wl,--as-needed)
target_compile_options(depthnav_python PRIVATE ${DEPTHNAV_WARNINGS})
target_compile_definitions(depthnav_python PRIVATE DEPTHNAV_VERSION="${PROJECT_VERSION}")

# Install into the interpreter's site directory for the install prefix: on Debian the
# posix_local scheme's platlib (/usr/local/lib/python3.11/dist-packages, which Debian's python3
# has on sys.path); elsewhere posix_prefix's. Relative to CMAKE_INSTALL_PREFIX; packagers
# override it (e.g. -DDEPTHNAV_PYTHON_INSTALL_DIR=lib/python3/dist-packages with prefix /usr).
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c [=[
import os, sysconfig
scheme = 'posix_local' if 'posix_local' in sysconfig.get_scheme_names() else 'posix_prefix'
root = '/PREFIX'
path = sysconfig.get_path('platlib', scheme, vars={'base': root, 'platbase': root})
# posix_local puts everything under <base>/local: the prefix itself is /usr/local.
base = root + '/local' if scheme == 'posix_local' else root
print(os.path.relpath(path, base), end='')
]=]
  OUTPUT_VARIABLE DEPTHNAV_PYTHON_SITE
  RESULT_VARIABLE DEPTHNAV_PYTHON_SITE_RC)
if(NOT DEPTHNAV_PYTHON_SITE_RC EQUAL 0 OR DEPTHNAV_PYTHON_SITE STREQUAL "")
  set(DEPTHNAV_PYTHON_SITE "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
endif()
set(DEPTHNAV_PYTHON_INSTALL_DIR "${DEPTHNAV_PYTHON_SITE}" CACHE STRING
    "Where the Python module is installed, relative to CMAKE_INSTALL_PREFIX")
install(TARGETS depthnav_python LIBRARY DESTINATION ${DEPTHNAV_PYTHON_INSTALL_DIR}
        COMPONENT python)

# pytest, on the module in the build tree (python3-pytest).
add_test(NAME python_pytest
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
set_tests_properties(python_pytest PROPERTIES TIMEOUT 300 ENVIRONMENT
  "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}/module;DEPTHNAV_CLI=$<TARGET_FILE:depthnav_cli>;PYTHONDONTWRITEBYTECODE=1")
# The plotting example on a synthetic frame (python3-matplotlib).
add_test(NAME python_example_plot
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/plot_navmesh.py
                 --output ${CMAKE_CURRENT_BINARY_DIR}/example-out/python_example.png)
set_tests_properties(python_example_plot PROPERTIES TIMEOUT 120 ENVIRONMENT
  "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}/module;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
# The fusion example on the shared redkitchen sequence (every 10th frame, to stay fast).
add_test(NAME python_example_fuse
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/fuse_redkitchen.py
                 --every 10 -o ${CMAKE_CURRENT_BINARY_DIR}/example-out/redkitchen.png)
set_tests_properties(python_example_fuse PROPERTIES TIMEOUT 120 ENVIRONMENT
  "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}/module;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
# pip install . and pip wheel . into fresh venvs, offline, reusing this build tree (seconds: the
# module is already built). Needs python3-venv (make deps).
add_test(NAME python_pip_install
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/pip_install_check.py
                 --source ${PROJECT_SOURCE_DIR} --build-dir ${PROJECT_BINARY_DIR}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/pip-test --python ${Python3_EXECUTABLE})
set_tests_properties(python_pip_install PROPERTIES TIMEOUT 300
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
# The Godot add-on (integrations/godot/) against depthnav's path query, headless with
# godot3-server (make deps installs it; without it the test is skipped, saying so).
add_test(NAME godot_paths
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/integrations/godot/tests/godot_paths.py
                 --cli $<TARGET_FILE:depthnav_cli> --work ${CMAKE_CURRENT_BINARY_DIR}/godot-test)
set_tests_properties(godot_paths PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77 ENVIRONMENT
  "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}/module;PYTHONDONTWRITEBYTECODE=1")
