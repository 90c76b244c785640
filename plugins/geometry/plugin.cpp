// Plugin `geometry`: 3D stages (back_project, centroid, masked_cloud, cylinder_ransac, plane_ransac,
// plane_contour, cluster, depth_cut, tangent_faces, outline_fit, depth_grow, silhouette_check). Algorithms
// in stages/geometry; one adapter file per stage here.
#include "graspflow/core/plugin.hpp"

namespace gf {
void register_back_project(Registry& r);
void register_centroid(Registry& r);
void register_masked_cloud(Registry& r);
void register_cylinder_ransac(Registry& r);
void register_plane_ransac(Registry& r);
void register_plane_contour(Registry& r);
void register_cluster(Registry& r);
void register_depth_cut(Registry& r);
void register_tangent_faces(Registry& r);
void register_outline_fit(Registry& r);
void register_depth_grow(Registry& r);
void register_silhouette_check(Registry& r);
void register_support_cut(Registry& r);
void register_concave_cut(Registry& r);
}  // namespace gf

static void register_geometry(gf::Registry* r) {
  gf::register_back_project(*r);
  gf::register_centroid(*r);
  gf::register_masked_cloud(*r);
  gf::register_cylinder_ransac(*r);
  gf::register_plane_ransac(*r);
  gf::register_plane_contour(*r);
  gf::register_cluster(*r);
  gf::register_depth_cut(*r);
  gf::register_tangent_faces(*r);
  gf::register_outline_fit(*r);
  gf::register_depth_grow(*r);
  gf::register_silhouette_check(*r);
  gf::register_support_cut(*r);
  gf::register_concave_cut(*r);
}

GF_PLUGIN("geometry", "0.1.0", register_geometry)
