# 3D geometry: back-projection, centroids, organized-cloud normals, cylinder / plane RANSAC, support-plane
# contour, Euclidean clustering. Plain functions on cv::Mat / Eigen / types.hpp (no runtime header).
add_library(graspflow_stages_geometry STATIC
  src/pinhole.cpp
  src/back_project.cpp
  src/normals.cpp
  src/cylinder_fit.cpp
  src/plane_fit.cpp
  src/plane_contour.cpp
  src/cluster.cpp
  src/depth_cut.cpp
  src/tangent_face.cpp
  src/outline_fit.cpp
  src/depth_grow.cpp
  src/silhouette_check.cpp
  src/support_cut.cpp
  src/concave_cut.cpp)
target_include_directories(graspflow_stages_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_stages_geometry PUBLIC graspflow_stage_types opencv_core opencv_imgproc Eigen3::Eigen)
