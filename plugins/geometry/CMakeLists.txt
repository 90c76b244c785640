graspflow_add_plugin(geometry
  SOURCES plugin.cpp back_project.cpp centroid.cpp masked_cloud.cpp cylinder_ransac.cpp plane_ransac.cpp
          plane_contour.cpp cluster.cpp depth_cut.cpp support_cut.cpp concave_cut.cpp tangent_faces.cpp
          outline_fit.cpp depth_grow.cpp silhouette_check.cpp
  LIBRARIES graspflow_types graspflow_stages_geometry)
