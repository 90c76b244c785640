# Geometry benchmarks (owner: geometry). bench_cylinder: cylinder_ransac vs PCL NormalEstimation +
# SACSegmentationFromNormals on the same masked cloud, in one process.
graspflow_bench(bench_cylinder SOURCES bench_cylinder.cpp LIBS graspflow_stages_geometry ${PCL_LIBRARIES})
target_include_directories(bench_cylinder PRIVATE ${PROJECT_SOURCE_DIR}/tests/stages)
