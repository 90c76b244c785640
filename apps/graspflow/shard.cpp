#include "graspflow/shard.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "graspflow/cli.hpp"
#include "graspflow/core/graspflow.hpp"

namespace gf::cli {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

constexpr const char* kFormat = "graspflow-shard 1";

// SHA-256 (FIPS 180-4), enough for file and identity digests; no dependency for it.
class Sha256 {
 public:
  void add(const unsigned char* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      block_[fill_++] = p[i];
      if (fill_ == 64) compress(), fill_ = 0;
    }
    bits_ += uint64_t(n) * 8;
  }
  std::string hex() {
    const uint64_t bits = bits_;
    const unsigned char one = 0x80, zero = 0;
    add(&one, 1);
    while (fill_ != 56) add(&zero, 1);
    unsigned char len[8];
    for (int i = 0; i < 8; ++i) len[i] = (unsigned char)(bits >> (56 - 8 * i));
    add(len, 8);
    std::string out;
    char buf[9];
    for (uint32_t v : h_) std::snprintf(buf, sizeof buf, "%08x", v), out += buf;
    return out;
  }

 private:
  static uint32_t rotr(uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }
  void compress() {
    static constexpr std::array<uint32_t, 64> k = {
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
        0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
        0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
        0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
        0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
        0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
        0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};
    uint32_t w[64];
    for (int i = 0; i < 16; ++i)
      w[i] = uint32_t(block_[4 * i]) << 24 | uint32_t(block_[4 * i + 1]) << 16 |
             uint32_t(block_[4 * i + 2]) << 8 | uint32_t(block_[4 * i + 3]);
    for (int i = 16; i < 64; ++i) {
      const uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    uint32_t a = h_[0], b = h_[1], c = h_[2], d = h_[3], e = h_[4], f = h_[5], g = h_[6], h = h_[7];
    for (int i = 0; i < 64; ++i) {
      const uint32_t t1 = h + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + k[i] + w[i];
      const uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
      h = g, g = f, f = e, e = d + t1, d = c, c = b, b = a, a = t1 + t2;
    }
    h_[0] += a, h_[1] += b, h_[2] += c, h_[3] += d, h_[4] += e, h_[5] += f, h_[6] += g, h_[7] += h;
  }
  std::array<uint32_t, 8> h_ = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  unsigned char block_[64] = {};
  std::size_t fill_ = 0;
  uint64_t bits_ = 0;
};

// "1, 5, 9-12" of a sorted list.
std::string ranges(const std::vector<int>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size();) {
    std::size_t j = i;
    while (j + 1 < v.size() && v[j + 1] == v[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += std::to_string(v[i]);
    if (j > i) out += (j == i + 1 ? ", " : "-") + std::to_string(v[j]);
    i = j + 1;
  }
  return out;
}

std::string shorten(const Json& j) {
  std::string s = j.dump();
  return s.size() > 160 ? s.substr(0, 157) + "..." : s;
}

void collect_graph_files(const GraphSpec& spec, const fs::path& top_dir, std::set<std::string>& seen,
                         Json& out) {
  for (const auto& n : spec.nodes) {
    if (!n.sub || n.sub->file.empty()) continue;
    const fs::path abs = fs::absolute(n.sub->file).lexically_normal();
    if (!seen.insert(abs.string()).second) continue;
    out.push_back(
        {{"file", abs.lexically_relative(top_dir).string()}, {"sha256", file_sha256(abs.string())}});
    collect_graph_files(*n.sub, top_dir, seen, out);
  }
}

}  // namespace

std::vector<int> ShardSpec::trials(int total) const {
  std::vector<int> v;
  for (int k = index; k < total; k += count) v.push_back(k);
  return v;
}

ShardSpec parse_shard(const std::string& text) {
  const std::string where = "--shard " + text + ": ";
  const auto slash = text.find('/');
  auto number = [&](const std::string& s, const char* what) {
    if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos)
      throw std::invalid_argument(where + "expected i/N, two whole numbers (shard i of N, i from 0); " +
                                  what + " is `" + s + "`");
    return std::stoi(s);
  };
  if (slash == std::string::npos)
    throw std::invalid_argument(where + "expected i/N (shard i of N, i from 0 to N-1), e.g. --shard 0/4");
  ShardSpec s;
  s.index = number(text.substr(0, slash), "i");
  s.count = number(text.substr(slash + 1), "N");
  if (s.count < 1) throw std::invalid_argument(where + "N must be at least 1");
  if (s.index >= s.count)
    throw std::invalid_argument(where + "i must be in 0.." + std::to_string(s.count - 1) +
                                " (shards are numbered from 0, as Slurm array task ids)");
  return s;
}

std::function<std::string(const std::string&)> shard_check() {
  return [](const std::string& text) -> std::string {
    try {
      parse_shard(text);
      return "";
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();  // CLI11 puts "--shard: " before it
      return m.rfind("--shard ", 0) == 0 ? m.substr(8) : m;
    }
  };
}

std::string sha256_hex(const std::string& bytes) {
  Sha256 h;
  h.add(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  return h.hex();
}

std::string file_sha256(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read `" + path + "` to hash it");
  Sha256 h;
  std::array<char, 65536> buf;
  while (f.read(buf.data(), buf.size()) || f.gcount() > 0)
    h.add(reinterpret_cast<const unsigned char*>(buf.data()), std::size_t(f.gcount()));
  return h.hex();
}

Json graph_files_identity(const std::string& graph) {
  std::vector<Diagnostic> diags;
  const GraphSpec spec = read_graph_file(graph, diags);
  const fs::path abs = fs::absolute(graph).lexically_normal();
  Json out = Json::array({{{"file", abs.filename().string()}, {"sha256", file_sha256(abs.string())}}});
  std::set<std::string> seen{abs.string()};
  collect_graph_files(spec, abs.parent_path(), seen, out);
  return out;
}

void write_shard(const std::string& dir, const Shard& s) {
  Json j{{"format", kFormat},
         {"kind", s.kind},
         {"identity", s.identity},
         {"identity_sha256", sha256_hex(s.identity.dump())},
         {"shard", {{"index", s.shard.index}, {"count", s.shard.count}}},
         {"total_trials", s.total_trials},
         {"trials", s.trials},
         {"records", s.records}};
  write_file_atomic((fs::path(dir) / "shard.json").string(), j.dump(1) + "\n");
}

Shard read_shard(const std::string& dir) {
  const std::string file = (fs::path(dir) / "shard.json").string();
  std::ifstream f(file);
  if (!f)
    throw std::runtime_error("merge: `" + file + "` does not exist: is `" + dir +
                             "` the --out folder of a `graspflow eval` or `graspflow batch` run?");
  Json j;
  try {
    j = Json::parse(f);
  } catch (const std::exception& e) {
    throw std::runtime_error("merge: `" + file +
                             "` is not valid JSON (a shard still being written?): " + e.what());
  }
  auto bad = [&](const std::string& why) { return std::runtime_error("merge: `" + file + "`: " + why); };
  if (!j.is_object() || j.value("format", "") != kFormat)
    throw bad(std::string("not a shard file of this graspflow (format `") + kFormat + "` expected)");
  Shard s;
  s.dir = dir;
  try {
    s.kind = j.at("kind").get<std::string>();
    s.identity = j.at("identity");
    s.identity_sha256 = j.at("identity_sha256").get<std::string>();
    s.shard.index = j.at("shard").at("index").get<int>();
    s.shard.count = j.at("shard").at("count").get<int>();
    s.total_trials = j.at("total_trials").get<int>();
    s.trials = j.at("trials").get<std::vector<int>>();
    s.records = j.at("records");
  } catch (const std::exception& e) {
    throw bad(std::string("a key is missing or of the wrong type: ") + e.what());
  }
  if (s.identity_sha256 != sha256_hex(s.identity.dump()))
    throw bad("identity_sha256 does not match its identity (the file was edited by hand?)");
  if (!s.records.is_array() || s.records.size() != s.trials.size())
    throw bad("holds " + std::to_string(s.records.size()) + " records for " +
              std::to_string(s.trials.size()) + " trials");
  for (std::size_t i = 0; i < s.trials.size(); ++i)
    if (s.trials[i] < 0 || s.trials[i] >= s.total_trials || (i > 0 && s.trials[i] <= s.trials[i - 1]))
      throw bad("trial list is not increasing within 0.." + std::to_string(s.total_trials - 1));
  return s;
}

Shard join_shards(const std::vector<Shard>& shards) {
  if (shards.empty()) throw std::runtime_error("merge: no shard folders given");
  std::vector<std::string> problems;
  const Shard& first = shards.front();
  for (const Shard& s : shards) {
    if (s.kind != first.kind) {
      problems.push_back("`" + s.dir + "` is a " + s.kind + " shard, `" + first.dir + "` a " + first.kind +
                         " shard");
      continue;
    }
    if (s.identity_sha256 == first.identity_sha256) continue;
    std::string what = "`" + s.dir + "` was run with other graph files, inputs or params than `" + first.dir +
                       "` (identity " + s.identity_sha256.substr(0, 12) + " vs " +
                       first.identity_sha256.substr(0, 12) + "):";
    std::set<std::string> keys;
    for (const auto& [k, v] : s.identity.items()) keys.insert(k);
    for (const auto& [k, v] : first.identity.items()) keys.insert(k);
    for (const auto& k : keys) {
      const Json a = s.identity.value(k, Json()), b = first.identity.value(k, Json());
      if (a != b) what += "\n    " + k + ": " + shorten(a) + " vs " + shorten(b);
    }
    problems.push_back(what);
  }
  if (problems.empty()) {
    const int total = first.total_trials;
    std::vector<std::vector<const Shard*>> owner(static_cast<std::size_t>(total));
    for (const Shard& s : shards)
      for (int k : s.trials) owner[std::size_t(k)].push_back(&s);
    std::vector<int> missing;
    std::map<std::string, std::vector<int>> doubled;  // "a, b" -> trials
    for (int k = 0; k < total; ++k) {
      const auto& o = owner[std::size_t(k)];
      if (o.empty()) missing.push_back(k);
      if (o.size() > 1) {
        std::string where;
        for (const Shard* s : o)
          where += (where.empty() ? "`" : ", `") + s->dir + "` (" + s->shard.str() + ")";
        doubled[where].push_back(k);
      }
    }
    if (!missing.empty()) {
      std::set<int> counts;
      for (const Shard& s : shards) counts.insert(s.shard.count);
      std::string which;
      if (counts.size() == 1) {
        const int n = *counts.begin();
        std::set<int> idx;
        for (int k : missing) idx.insert(k % n);
        for (int i : idx) which += (which.empty() ? "" : ", ") + std::to_string(i) + "/" + std::to_string(n);
        which = " (theirs is shard " + which + ", not given or not finished)";
      }
      problems.push_back(std::to_string(missing.size()) + " of " + std::to_string(total) +
                         " trials missing: " + ranges(missing) + which);
    }
    for (const auto& [where, ks] : doubled)
      problems.push_back(std::to_string(ks.size()) +
                         (ks.size() == 1 ? " trial doubled: " : " trials doubled: ") + ranges(ks) + ", in " +
                         where);
  }
  if (!problems.empty()) {
    std::string msg = "merge: the shards do not join into one run:";
    for (const auto& p : problems) msg += "\n  " + p;
    throw std::runtime_error(msg);
  }
  Shard out;
  out.dir = "";
  out.kind = first.kind;
  out.identity = first.identity;
  out.identity_sha256 = first.identity_sha256;
  out.total_trials = first.total_trials;
  std::vector<std::pair<int, Json>> all;
  for (const Shard& s : shards)
    for (std::size_t i = 0; i < s.trials.size(); ++i) all.emplace_back(s.trials[i], s.records[i]);
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [k, r] : all) {
    out.trials.push_back(k);
    out.records.push_back(std::move(r));
  }
  return out;
}

}  // namespace gf::cli
