// Benchmarks report figures (one key each) to $GRASPFLOW_BENCH_OUT/<bench name>.json; scripts/bench.sh
// merges every file into out/bench/bench.json. Figures are ratios against a baseline measured in the
// same process wherever a comparison is meant.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

namespace gf::bench {

inline void write_figures(const std::string& bench_name, const nlohmann::json& figures) {
  const char* dir = std::getenv("GRASPFLOW_BENCH_OUT");
  std::filesystem::path out = dir ? dir : "out/bench";
  std::filesystem::create_directories(out);
  auto tmp = out / (bench_name + ".json.tmp");
  {
    std::ofstream f(tmp);
    f << figures.dump(2) << "\n";
  }
  std::filesystem::rename(tmp, out / (bench_name + ".json"));
  std::cout << bench_name << ": " << figures.dump() << "\n";
}

}  // namespace gf::bench
