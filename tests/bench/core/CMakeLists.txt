find_package(benchmark REQUIRED)
graspflow_bench(bench_core SOURCES bench_core.cpp LIBS graspflow_core benchmark::benchmark)
target_compile_definitions(bench_core PRIVATE GF_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/plugins")
add_dependencies(bench_core graspflow_test_testing)
