# Unit and accuracy tests of stages/ (plain functions, no runtime), one executable per feature.

# ---- vision (stages/vision, plugins/vision): owner "vision" ------------------------------------------------
graspflow_test(test_hsv_threshold SOURCES test_hsv_threshold.cpp LIBS graspflow_stages_vision opencv_imgcodecs)
# test_blob_detect also runs the example detection graphs (examples/graphs/*.json) through the vision plugin.
graspflow_test(test_blob_detect SOURCES test_blob_detect.cpp
               LIBS graspflow_stages_vision graspflow_core graspflow_types opencv_imgcodecs opencv_features2d)
add_dependencies(test_blob_detect graspflow_vision)
graspflow_test(test_circularity SOURCES test_circularity.cpp LIBS graspflow_stages_vision)
graspflow_test(test_contour_axis SOURCES test_contour_axis.cpp LIBS graspflow_stages_vision)
graspflow_test(test_verify SOURCES test_verify.cpp LIBS graspflow_stages_vision)
graspflow_test(test_select SOURCES test_select.cpp LIBS graspflow_stages_vision)
# ---- end vision ----------------------------------------------------------------------------------------------

# ---- geometry (stages/geometry, plugins/geometry): owner "geometry" ----------------------------------------
# geometry_synth.hpp renders analytic depth scenes (floor, boxes, cylinders) for these tests.
graspflow_test(test_cylinder_fit SOURCES test_cylinder_fit.cpp LIBS graspflow_stages_geometry graspflow_stages_sim ${PCL_LIBRARIES})
graspflow_test(test_cylinder_shapes SOURCES test_cylinder_shapes.cpp
               LIBS graspflow_stages_geometry graspflow_stages_sim ${PCL_LIBRARIES})
graspflow_test(test_tangent_face SOURCES test_tangent_face.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_outline_fit SOURCES test_outline_fit.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_depth_grow SOURCES test_depth_grow.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_silhouette_check SOURCES test_silhouette_check.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_depth_cut SOURCES test_depth_cut.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_support_cut SOURCES test_support_cut.cpp
               LIBS graspflow_stages_geometry graspflow_stages_sim graspflow_stages_vision)
graspflow_test(test_concave_cut SOURCES test_concave_cut.cpp
               LIBS graspflow_stages_geometry graspflow_stages_sim)
graspflow_test(test_back_project SOURCES test_back_project.cpp LIBS graspflow_stages_geometry graspflow_stages_vision)
graspflow_test(test_centroid SOURCES test_centroid.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_normals SOURCES test_normals.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_plane_fit SOURCES test_plane_fit.cpp LIBS graspflow_stages_geometry)
graspflow_test(test_plane_contour SOURCES test_plane_contour.cpp LIBS graspflow_stages_geometry graspflow_stages_sim)
# test_cluster also runs graphs/tabletop_cylinder.json through the geometry (and io) plugins.
graspflow_test(test_cluster SOURCES test_cluster.cpp LIBS graspflow_stages_geometry graspflow_core graspflow_types)
add_dependencies(test_cluster graspflow_geometry)
if(TARGET graspflow_io)
  add_dependencies(test_cluster graspflow_io)
endif()
# ---- end geometry --------------------------------------------------------------------------------------------

# ---- grasp (stages/grasp, plugins/grasp): owner "grasp" --------------------------------------------------
graspflow_test(test_pose_estimator SOURCES test_pose_estimator.cpp LIBS graspflow_stages_grasp)
# ---- end grasp -----------------------------------------------------------------------------------------------
