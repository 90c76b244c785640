// bench_sim: frames per second of the simulator at 640x480 on one core (thread CPU time), on the mission
// world seen from the scan altitude (floor, two shelves, six objects). Figures: sim_fps (render() with the
// world's Kinect noise), sim_frame_ms, sim_exact_fps (render_exact()), and each as a ratio to a baseline run
// in the same process: filling three allocated 640x480 buffers with constants (the memory traffic every frame
// needs).
#include <cstdio>
#include <ctime>

#include "bench_figures.hpp"
#include "graspflow/stages/sim/camera_path.hpp"
#include "graspflow/stages/sim/simulator.hpp"

namespace sim = gf::sim;

// Thread CPU time, not wall time: the figure is "on one core" even when other jobs share the machine.
static double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

template <typename F>
static double seconds_per_call(int n, F&& f) {
  f();  // warm-up
  double t0 = cpu_now();
  for (int i = 0; i < n; ++i) f();
  return (cpu_now() - t0) / n;
}

int main() {
  sim::World w = sim::builtin_world("mission");
  sim::Simulator s(w, 1);
  sim::CameraPath path = sim::CameraPath::hover(w);
  const int n = 300;
  int64_t t = 0;
  double noisy = seconds_per_call(n, [&] {
    t += 33'333'333;
    sim::Frame f = s.render(path.at(double(t) * 1e-9), t);
  });
  double exact = seconds_per_call(n, [&] {
    t += 33'333'333;
    sim::Frame f = s.render_exact(path.at(double(t) * 1e-9), t);
  });
  cv::Mat rgb(480, 640, CV_8UC3), depth(480, 640, CV_32FC1), ids(480, 640, CV_32SC1);
  double baseline = seconds_per_call(n, [&] {
    rgb.setTo(cv::Scalar(1, 2, 3));
    depth.setTo(cv::Scalar(1.0));
    ids.setTo(cv::Scalar(-1));
  });
  nlohmann::json figures{{"sim_fps", 1.0 / noisy},
                         {"sim_frame_ms", noisy * 1e3},
                         {"sim_exact_fps", 1.0 / exact},
                         {"sim_exact_frame_ms", exact * 1e3},
                         {"sim_frame_vs_buffer_fill", noisy / baseline},
                         {"sim_exact_vs_buffer_fill", exact / baseline},
                         {"sim_width", w.camera.width},
                         {"sim_height", w.camera.height}};
  gf::bench::write_figures("bench_sim", figures);
  return 0;
}
