find_package(GTest REQUIRED)
include(GoogleTest)

# Sanitizer builds: LeakSanitizer ignores fontconfig's process-lifetime caches (Cairo's text
# goes through it); every test, and the CLI runs they start, get this.
set(DEPTHNAV_TEST_ENV "")
if(DEPTHNAV_SANITIZE)
  set(DEPTHNAV_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()

# Shared test helpers (fixtures, PNG writers for malformed inputs).
add_library(depthnav_test_support STATIC support.cpp)
target_link_libraries(depthnav_test_support PUBLIC depthnav GTest::gtest PNG::PNG
                                                   nlohmann_json::nlohmann_json)
target_compile_options(depthnav_test_support PRIVATE ${DEPTHNAV_WARNINGS})
target_compile_definitions(depthnav_test_support PUBLIC
  DEPTHNAV_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  DEPTHNAV_CLI="$<TARGET_FILE:depthnav_cli>")

foreach(name geometry thesis_fixture surface io e2e_synth real_data path walkable regions cli bench export datasets pcd live meshes render floor partition planes fusion track view input agent_raster)
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE depthnav_test_support GTest::gtest_main)
  target_compile_options(test_${name} PRIVATE ${DEPTHNAV_WARNINGS})
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600
                       ENVIRONMENT "${DEPTHNAV_TEST_ENV}")
endforeach()
add_dependencies(test_cli depthnav_cli)

# The table of build options against validate(), the CLI and the README (reads README.md).
add_executable(test_options test_options.cpp)
target_link_libraries(test_options PRIVATE depthnav_test_support GTest::gtest_main)
target_compile_options(test_options PRIVATE ${DEPTHNAV_WARNINGS})
target_compile_definitions(test_options PRIVATE DEPTHNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_options DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600
                     ENVIRONMENT "${DEPTHNAV_TEST_ENV}")
add_dependencies(test_options depthnav_cli)
add_dependencies(test_bench depthnav_cli)
add_dependencies(test_datasets depthnav_cli)
add_dependencies(test_input depthnav_cli)
target_link_libraries(test_pcd PRIVATE liblzf::liblzf)
add_dependencies(test_live depthnav_cli)
add_dependencies(test_fusion depthnav_cli)
target_link_libraries(test_render PRIVATE PkgConfig::CAIRO)
add_dependencies(test_render depthnav_cli)
target_link_libraries(test_view PRIVATE ${HTTPLIB_LINK_LIBRARIES})
target_compile_options(test_view PRIVATE ${HTTPLIB_CFLAGS_OTHER})
add_dependencies(test_view depthnav_cli)

target_include_directories(test_partition PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(test_planes PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(test_agent_raster PRIVATE ${PROJECT_SOURCE_DIR}/src)

# The Open3D baseline (only where its library is built: Open3D found, no sanitizers).
if(TARGET depthnav_open3d)
  add_executable(test_open3d_baseline test_open3d_baseline.cpp)
  target_link_libraries(test_open3d_baseline PRIVATE depthnav_open3d depthnav_test_support
                                                     GTest::gtest_main)
  target_compile_options(test_open3d_baseline PRIVATE ${DEPTHNAV_WARNINGS})
  # One OpenMP thread: Open3D opens a parallel region per 16^3 block per frame and its threads
  # spin-wait; on a busy 2-core machine two threads made Integrate ~9x slower (median) than one.
  gtest_discover_tests(test_open3d_baseline DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600
                       ENVIRONMENT "OMP_NUM_THREADS=1")
endif()

# Fuzz corpus replay (the libFuzzer targets themselves: make fuzz).
add_executable(test_fuzz_regressions test_fuzz_regressions.cpp fuzz/fuzz_targets.cpp)
target_link_libraries(test_fuzz_regressions PRIVATE depthnav_test_support GTest::gtest_main)
target_include_directories(test_fuzz_regressions PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_fuzz_regressions PRIVATE DEPTHNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(test_fuzz_regressions PRIVATE ${DEPTHNAV_WARNINGS})
gtest_discover_tests(test_fuzz_regressions DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600
                     ENVIRONMENT "${DEPTHNAV_TEST_ENV}")

# The installed package, used by a project outside this tree (CMake package and pkg-config).
# Not in sanitizer builds: the installed library would need the consumer built with them too.
if(NOT DEPTHNAV_SANITIZE)
  set(DEPTHNAV_TEST_PYTHON "")  # also import the installed Python module, when it is built
  if(DEPTHNAV_BUILD_PYTHON)
    set(DEPTHNAV_TEST_PYTHON ${Python3_EXECUTABLE})
  endif()
  add_test(NAME install_consumer
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
                   -DCXX=${CMAKE_CXX_COMPILER} -DPYTHON=${DEPTHNAV_TEST_PYTHON}
                   -DPYTHON_DIR=${DEPTHNAV_PYTHON_INSTALL_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/install_and_build.cmake)
  set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
endif()
target_include_directories(test_fusion PRIVATE ${PROJECT_SOURCE_DIR}/src)

# depthnav view in a real browser (tests/browser/): Debian's chromium driven by puppeteer-core,
# which a fixture installs into the build folder (npm ci). Not in sanitizer builds (test_view
# covers the server there). Missing node, npm or chromium fails these tests: make test installs
# them.
if(NOT DEPTHNAV_SANITIZE)
  find_program(DEPTHNAV_NODE node)
  find_program(DEPTHNAV_NPM npm)
  find_program(DEPTHNAV_CHROMIUM chromium)
  set(DEPTHNAV_BROWSER_DIR ${CMAKE_CURRENT_BINARY_DIR}/browser)
  set(DEPTHNAV_BROWSER_CASES pixels path nopath html stats live)
  if(DEPTHNAV_NODE AND DEPTHNAV_NPM AND DEPTHNAV_CHROMIUM)
    add_test(NAME browser_npm_ci
             COMMAND ${CMAKE_COMMAND} -DNPM=${DEPTHNAV_NPM} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/browser
                     -DDIR=${DEPTHNAV_BROWSER_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/browser/npm_ci.cmake)
    set_tests_properties(browser_npm_ci PROPERTIES FIXTURES_SETUP browser_node TIMEOUT 600)
    foreach(name ${DEPTHNAV_BROWSER_CASES})
      add_test(NAME browser_${name}
               COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${DEPTHNAV_BROWSER_DIR}/node_modules
                       DEPTHNAV_CLI=$<TARGET_FILE:depthnav_cli> CHROMIUM=${DEPTHNAV_CHROMIUM}
                       DEPTHNAV_TEST_DIR=${DEPTHNAV_BROWSER_DIR}/work
                       ${DEPTHNAV_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/view.test.js ${name})
      set_tests_properties(browser_${name} PROPERTIES FIXTURES_REQUIRED browser_node TIMEOUT 180)
    endforeach()
  else()
    foreach(name ${DEPTHNAV_BROWSER_CASES})
      add_test(NAME browser_${name}
               COMMAND sh -c "echo 'browser_${name}: needs node, npm and chromium (found: node=${DEPTHNAV_NODE} npm=${DEPTHNAV_NPM} chromium=${DEPTHNAV_CHROMIUM}); run make deps' >&2; exit 1")
    endforeach()
  endif()
endif()
