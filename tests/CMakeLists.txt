find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (fixtures, PNG writers for malformed inputs).
add_library(depthnav_test_support STATIC support.cpp)
target_link_libraries(depthnav_test_support PUBLIC depthnav GTest::gtest PNG::PNG
                                                   nlohmann_json::nlohmann_json)
target_compile_options(depthnav_test_support PRIVATE ${DEPTHNAV_WARNINGS})
target_compile_definitions(depthnav_test_support PUBLIC
  DEPTHNAV_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  DEPTHNAV_CLI="$<TARGET_FILE:depthnav_cli>")

foreach(name geometry thesis_fixture surface io e2e_synth real_data path walkable regions cli bench export datasets pcd live meshes render)
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE depthnav_test_support GTest::gtest_main)
  target_compile_options(test_${name} PRIVATE ${DEPTHNAV_WARNINGS})
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)
endforeach()
add_dependencies(test_cli depthnav_cli)
add_dependencies(test_bench depthnav_cli)
add_dependencies(test_datasets depthnav_cli)
target_link_libraries(test_pcd PRIVATE liblzf::liblzf)
add_dependencies(test_live depthnav_cli)
target_link_libraries(test_render PRIVATE PkgConfig::CAIRO)
add_dependencies(test_render depthnav_cli)
