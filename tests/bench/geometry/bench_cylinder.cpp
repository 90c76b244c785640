// bench_cylinder: our cylinder_ransac path (normals from the organized depth image + two-point-plus-normals
// RANSAC + least squares) against PCL's tutorial path (NormalEstimation k = 50 on a k-d tree +
// SACSegmentationFromNormals SACMODEL_CYLINDER, SAC_RANSAC, normal distance weight 0.1, 10000 iterations,
// threshold 0.05, radius limits [0, 0.1]) on the same masked cloud: an 8 cm x 20 cm cylinder lying on the
// floor at yaw 30 deg, seen from 20 cm above its top (analytic, noise-free depth, 640x480, f = 525).
// Figures: cylinder_vs_pcl_speedup (PCL time / ours, best of runs each, thread CPU time), times, yaw errors,
// radii. Ours is timed with the lying constraint (the top-grasp configuration) and free (`_free_` keys).
#include <malloc.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "bench_figures.hpp"
#include "geometry_synth.hpp"
#include "graspflow/stages/geometry/cylinder_fit.hpp"
#include "graspflow/stages/geometry/normals.hpp"

using namespace gf;
// Thread CPU time: the benchmark machine is shared, and wall time would count other processes' slices.
// Both paths are single-threaded.
struct Clock {
  using time_point = double;  // ms
  static double now() {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
  }
};
static double ms_since(double t0) {
  return Clock::now() - t0;
}
static double yaw_err(double fit_deg, double true_deg) {
  double e = std::fmod(std::abs(fit_deg - true_deg), 180.0);
  return std::min(e, 180 - e);
}

int main() {
  // Fresh pages cost ~10 us each in this project's sandboxed machines (a 4 MB buffer: 10 ms), which would
  // time the kernel rather than either algorithm: keep freed memory in the heap for both paths alike.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  const Camera cam;
  const double yaw_true = 30;
  const double yaw = yaw_true * synth::kPi / 180;
  synth::Scene scene;
  const synth::Cyl cyl{{0, 0, 0.04}, {std::cos(yaw), std::sin(yaw), 0}, 0.04, 0.20};
  scene.cylinders.push_back(cyl);
  const auto T = synth::look_at({0, 0, 0.08 + 0.20}, cyl.center, Eigen::Vector3d::UnitX());
  const synth::Render r = synth::render(scene, cam, T);
  const cv::Mat mask = r.mask(10);

  // The masked cloud as PCL sees it: every masked pixel with depth, world frame.
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u) {
      const float z = r.depth.at<float>(v, u);
      if (!mask.at<uchar>(v, u) || !std::isfinite(z)) continue;
      const Eigen::Vector3d p = synth::pixel_point(cam, T, u, v, z);
      cloud->push_back(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())));
    }
  std::printf("masked cloud: %zu points\n", cloud->size());

  // Ours: normals from the organized image (stride 2) + fit, free axis and lying constraint.
  geometry::CloudConfig pc;
  geometry::CylinderConfig free_cfg, lying_cfg;
  lying_cfg.axis_perpendicular_to = Eigen::Vector3d::UnitZ();
  std::vector<double> t_free, t_lying;
  Cylinder c_free, c_lying;
  for (int i = 0; i < 60; ++i) {
    auto t0 = Clock::now();
    const Points pts = geometry::masked_cloud(r.depth, cam, mask, T, pc);
    c_free = geometry::fit_cylinder(pts, free_cfg);
    t_free.push_back(ms_since(t0));
    t0 = Clock::now();
    const Points pts2 = geometry::masked_cloud(r.depth, cam, mask, T, pc);
    c_lying = geometry::fit_cylinder(pts2, lying_cfg);
    t_lying.push_back(ms_since(t0));
  }
  std::sort(t_free.begin(), t_free.end());
  std::sort(t_lying.begin(), t_lying.end());

  // PCL: the cylinder tutorial's parameters.
  std::vector<double> t_pcl;
  double pcl_radius = 0, pcl_yaw = 0;
  for (int i = 0; i < 2; ++i) {
    const auto t0 = Clock::now();
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>());
    pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
    ne.setSearchMethod(tree);
    ne.setInputCloud(cloud);
    ne.setKSearch(50);
    ne.compute(*normals);
    pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
    seg.setOptimizeCoefficients(true);
    seg.setModelType(pcl::SACMODEL_CYLINDER);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setNormalDistanceWeight(0.1);
    seg.setMaxIterations(10000);
    seg.setDistanceThreshold(0.05);
    seg.setRadiusLimits(0, 0.1);
    seg.setInputCloud(cloud);
    seg.setInputNormals(normals);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coef;
    seg.segment(inliers, coef);
    t_pcl.push_back(ms_since(t0));
    if (coef.values.size() == 7) {
      pcl_radius = coef.values[6];
      pcl_yaw = geometry::axis_yaw_deg({coef.values[3], coef.values[4], coef.values[5]});
    }
    std::printf("pcl run %d: %.1f ms, %zu inliers\n", i, t_pcl.back(), inliers.indices.size());
  }
  const double pcl_ms = *std::min_element(t_pcl.begin(), t_pcl.end());

  // The mission's view: the same cylinder from 0.75 m (640x480, about 9,000 masked pixels): masked cloud
  // with normals + lying fit, median of 200 runs (DESIGN.md: sub-millisecond per fit).
  const auto T75 = synth::look_at({0.02, 0.01, 0.75}, cyl.center, Eigen::Vector3d::UnitX());
  const synth::Render r75 = synth::render(scene, cam, T75);
  const cv::Mat mask75 = r75.mask(10);
  std::vector<double> t_view;
  Cylinder c_view;
  for (int i = 0; i < 200; ++i) {
    const auto t0 = Clock::now();
    c_view = geometry::fit_cylinder(geometry::masked_cloud(r75.depth, cam, mask75, T75, pc), lying_cfg);
    t_view.push_back(ms_since(t0));
  }
  std::sort(t_view.begin(), t_view.end());
  const double ours_ms = t_lying[0], free_ms = t_free[0];
  nlohmann::json fig{{"masked_points", cloud->size()},
                     {"cylinder_vs_pcl_speedup", pcl_ms / ours_ms},
                     {"cylinder_free_vs_pcl_speedup", pcl_ms / free_ms},
                     {"cylinder_ransac_ms", ours_ms},
                     {"cylinder_ransac_ms_p50", t_lying[t_lying.size() / 2]},
                     {"cylinder_ransac_free_ms", free_ms},
                     {"cylinder_ransac_free_ms_p50", t_free[t_free.size() / 2]},
                     {"pcl_cylinder_ms", pcl_ms},
                     {"cylinder_yaw_err_deg", yaw_err(c_lying.yaw_deg, yaw_true)},
                     {"cylinder_free_yaw_err_deg", yaw_err(c_free.yaw_deg, yaw_true)},
                     {"pcl_cylinder_yaw_err_deg", yaw_err(pcl_yaw, yaw_true)},
                     {"cylinder_radius_m", c_lying.radius_m},
                     {"cylinder_free_radius_m", c_free.radius_m},
                     {"pcl_cylinder_radius_m", pcl_radius},
                     {"cylinder_points_fitted", c_lying.candidates},
                     {"cylinder_view075_ms_p50", t_view[t_view.size() / 2]},
                     {"cylinder_view075_ms_p90", t_view[t_view.size() * 9 / 10]},
                     {"cylinder_view075_yaw_err_deg", yaw_err(c_view.yaw_deg, yaw_true)},
                     {"cylinder_view075_points", c_view.candidates}};
  gf::bench::write_figures("bench_cylinder", fig);
  return 0;
}
