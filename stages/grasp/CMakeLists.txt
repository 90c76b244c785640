# Grasp planning: from class, cylinder, plane edge and centroid to a grasp (mode, point, approach pose).
add_library(graspflow_stages_grasp STATIC pose_estimator.cpp)
target_include_directories(graspflow_stages_grasp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_stages_grasp PUBLIC graspflow_stage_types Eigen3::Eigen)
