// bench_campaign: throughput of the mission campaign (eval --protocol mission) on generated worlds, 2 jobs,
// perfect and noisy odometry: campaign_worlds_per_min_<mode> over the first kWorlds worlds of seed 1, with
// 1 job as the baseline in the same process (campaign_worlds_per_min_1j_<mode>,
// campaign_jobs2_speedup_<mode>; over processes: bench_shard's campaign_worlds_per_min_1p / _2p), and the
// projected wall time of the acceptance run (200 worlds in both modes, 2 jobs). The campaign's figures of
// those worlds are recorded too, so a throughput is never read without what was flown.
#include <iostream>

#include "bench_figures.hpp"
#include "graspflow/mission/campaign.hpp"

using namespace gf::mission;

int main() {
  constexpr int kWorlds = 20;
  nlohmann::json fig;
  double projected_s = 0;
  for (Odometry o : {Odometry::Perfect, Odometry::Noisy}) {
    const std::string k = std::string("campaign_") + to_string(o);
    double per_min[3] = {0, 0, 0};
    for (int jobs : {1, 2}) {
      CampaignConfig cfg;
      cfg.trials = kWorlds;
      cfg.seed = 1;
      cfg.odometry = o;
      cfg.jobs = jobs;
      CampaignReport rep = run_campaign(cfg);
      per_min[jobs] = rep.timing_json()["worlds_per_min"].get<double>();
      if (jobs == 2) {
        std::cout << rep.table() << "\n";
        const nlohmann::json j = rep.to_json();
        for (const char* f : {"graspable", "grasped", "false_grasps", "collisions", "revisits", "unfinished"})
          fig[k + "20_" + f] = j[f];
      }
    }
    fig["campaign_worlds_per_min_" + std::string(to_string(o))] = per_min[2];
    fig["campaign_worlds_per_min_1j_" + std::string(to_string(o))] = per_min[1];  // 1 job (thread)
    fig["campaign_jobs2_speedup_" + std::string(to_string(o))] = per_min[2] / per_min[1];
    projected_s += 200 * 60.0 / per_min[2];
  }
  fig["campaign_200x2_projected_min"] = projected_s / 60;
  gf::bench::write_figures("bench_campaign", fig);
  return 0;
}
