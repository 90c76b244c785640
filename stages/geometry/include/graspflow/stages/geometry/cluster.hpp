// Tabletop clustering for clouds without colour (PCL's cylinder / cluster-extraction tutorials): drop the
// support plane's points and everything below it, then keep the largest Euclidean cluster (points linked
// when closer than cluster_tolerance_m). Neighbours come from a hash grid of cluster_tolerance_m cells, so
// no k-d tree is built. Normals, when present, follow their points.
#pragma once

#include "graspflow/stages/types.hpp"

namespace gf::geometry {

struct ClusterConfig {
  double cluster_tolerance_m = 0.02;
  int min_cluster_points = 50;
  double plane_distance_m = 0.01;  // points less than this above the plane (or below it) are removed
};

// `plane` may be null or invalid: then no point is removed before clustering.
Points largest_cluster(const Points& cloud, const Plane* plane, const ClusterConfig& cfg = {});

}  // namespace gf::geometry
