find_package(benchmark REQUIRED)

add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE depthnav benchmark::benchmark)
target_compile_options(bench_pipeline PRIVATE ${DEPTHNAV_WARNINGS})


add_executable(bench_path bench_path.cpp)
target_link_libraries(bench_path PRIVATE depthnav benchmark::benchmark)
target_compile_options(bench_path PRIVATE ${DEPTHNAV_WARNINGS})
