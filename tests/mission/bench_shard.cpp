// bench_shard: campaign throughput over processes, the way a cluster scales it: the first kWorlds generated
// worlds of seed 1 (perfect odometry, 1 job each) flown by one `graspflow eval` process
// (campaign_worlds_per_min_1p) and by two shard processes at once, --shard 0/2 and 1/2, then merged
// (campaign_worlds_per_min_2p, the slowest shard's wall time; campaign_procs2_speedup = 2p / 1p). The
// merged eval.json is compared with the single process's (campaign_2p_merged_identical: 1 when the same
// bytes), so a throughput is never read from a run that computed something else.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "bench_figures.hpp"

namespace fs = std::filesystem;

namespace {

double timed(const std::string& cmd) {
  const auto t0 = std::chrono::steady_clock::now();
  if (std::system(cmd.c_str()) != 0) {
    std::cerr << "bench_shard: failed: " << cmd << "\n";
    std::exit(1);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

int main() {
  constexpr int kWorlds = 20;
  const fs::path tmp = fs::temp_directory_path() / ("gf_bench_shard_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const std::string eval = std::string(GF_CLI) + " eval --protocol mission --trials " +
                           std::to_string(kWorlds) + " --seed 1 --jobs 1 --graphs " GF_SOURCE_DIR "/graphs";
  const std::string quiet = " >/dev/null 2>&1";
  const double one = timed(eval + " --out " + (tmp / "one").string() + quiet);
  double shard_s[2] = {0, 0};
  std::thread a([&] { shard_s[0] = timed(eval + " --shard 0/2 --out " + (tmp / "s0").string() + quiet); });
  std::thread b([&] { shard_s[1] = timed(eval + " --shard 1/2 --out " + (tmp / "s1").string() + quiet); });
  a.join();
  b.join();
  timed(std::string(GF_CLI) + " merge " + (tmp / "s0").string() + " " + (tmp / "s1").string() + " --out " +
        (tmp / "merged").string() + quiet);
  const double two = std::max(shard_s[0], shard_s[1]);
  const bool same = slurp(tmp / "one" / "eval.json") == slurp(tmp / "merged" / "eval.json");
  nlohmann::json fig{{"campaign_worlds_per_min_1p", 60.0 * kWorlds / one},
                     {"campaign_worlds_per_min_2p", 60.0 * kWorlds / two},
                     {"campaign_procs2_speedup", one / two},
                     {"campaign_2p_merged_identical", same ? 1 : 0}};
  fs::remove_all(tmp);
  gf::bench::write_figures("bench_shard", fig);
  return same ? 0 : 1;
}
