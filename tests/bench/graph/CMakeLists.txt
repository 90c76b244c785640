# bench_graph: the shipped graphs end to end (top_grasp latency per frame, detect streaming 1 vs 2 threads).
if(TARGET graspflow_test_scenes)
  graspflow_bench(bench_graph SOURCES bench_graph.cpp LIBS graspflow_test_scenes TBB::tbb)
  target_compile_definitions(bench_graph PRIVATE GF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(bench_graph graspflow_vision graspflow_geometry graspflow_grasp)
endif()
