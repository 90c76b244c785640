// cluster node: points (+ support plane) -> the largest Euclidean cluster above the plane
// (stages/geometry/cluster.hpp).
#include "graspflow/stages/geometry/cluster.hpp"

#include "common.hpp"

namespace gf {

class ClusterNode final : public Stage {
 public:
  enum In { kPoints, kPlane };
  enum Out { kPoints_ };

  static Contract contract() {
    Contract c{"cluster",
               "Tabletop segmentation without colour: remove the support plane's points and those below it, "
               "keep the largest Euclidean cluster (normals follow their points)."};
    c.input("points", "points", "cloud, world frame");
    c.input("plane", "plane", "support plane (plane_ransac); absent or invalid: nothing removed", true);
    c.output("points", "points", "the largest cluster, or empty with a reason");
    c.param_double("cluster_tolerance_m", 0.02, 0.0005, 10, "m", "points closer than this are linked");
    c.param_int("min_cluster_points", 50, 1, 100'000'000, "", "a smaller largest cluster: empty result");
    c.param_double("plane_distance_m", 0.01, -10, 10, "m",
                   "points less than this above the plane are removed");
    return c;
  }

  explicit ClusterNode(const Params& p)
      : cfg_{p.get_double("cluster_tolerance_m"), int(p.get_int("min_cluster_points")),
             p.get_double("plane_distance_m")} {}

  void process(Context& ctx) override {
    const Plane* plane = ctx.has(kPlane) ? &ctx.input<Plane>(kPlane) : nullptr;
    ctx.output(kPoints_, geometry::largest_cluster(ctx.input<Points>(kPoints), plane, cfg_));
  }

 private:
  geometry::ClusterConfig cfg_;
};

void register_cluster(Registry& r) {
  r.add<ClusterNode>();
}

}  // namespace gf
