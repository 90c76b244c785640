#include "graspflow/batch.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "graspflow/cli.hpp"
#include "graspflow/shard.hpp"

namespace gf::cli {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

std::string fmt(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

// tum, pcd, world or bag; "" with why it is none of them.
std::string kind_of(const fs::path& p, std::string* why) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    if (fs::exists(p / "rgb.txt", ec) && fs::exists(p / "depth.txt", ec)) return "tum";
    for (const auto& e : fs::directory_iterator(p, ec))
      if (e.path().extension() == ".pcd") return "pcd";
    *why = "a folder with neither rgb.txt and depth.txt (TUM RGB-D) nor .pcd files";
    return "";
  }
  if (!fs::exists(p, ec)) {
    *why = "no such file or folder";
    return "";
  }
  const std::string ext = p.extension().string();
  if (ext == ".pcd") return "pcd";
  if (ext == ".json") return "world";
  if (ext == ".bag") return "bag";
  *why = "not a recording: a TUM RGB-D folder, a .pcd file or folder, a ROS 1 .bag, or a world .json";
  return "";
}

uint64_t u64(const Json& j, const char* key) {
  if (!j.contains(key) || !j.at(key).is_number_unsigned())
    throw std::runtime_error(std::string("record: no count `") + key + "`");
  return j.at(key).get<uint64_t>();
}
std::string text(const Json& j, const char* key) {
  if (!j.contains(key) || !j.at(key).is_string())
    throw std::runtime_error(std::string("record: no string `") + key + "`");
  return j.at(key).get<std::string>();
}

int combination_count(const Json& identity) {
  int c = 1;
  for (const auto& s : identity.at("sweep")) c *= int(s.at("values").size());
  return c;
}

// Sums of items' figures.
struct Totals {
  int items = 0, failed = 0;
  uint64_t frames = 0, delivered = 0, dropped = 0;
  Json outputs = Json::object();
  void add(const BatchItem& it) {
    ++items;
    failed += !it.error.empty();
    frames += it.frames, delivered += it.delivered, dropped += it.dropped;
    for (const auto& [name, f] : it.outputs.items()) {
      Json& sum = outputs[name];
      for (const char* k : {"frames", "elements", "errors"})
        sum[k] = (sum.contains(k) ? sum[k].get<uint64_t>() : uint64_t(0)) + f.at(k).get<uint64_t>();
    }
  }
  Json json() const {
    return {{"items", items},         {"failed", failed},   {"frames", frames},
            {"delivered", delivered}, {"dropped", dropped}, {"outputs", outputs}};
  }
};

}  // namespace

Recordings find_recordings(const std::string& list_or_dir) {
  Recordings out;
  std::error_code ec;
  const fs::path arg(list_or_dir);
  std::vector<std::pair<fs::path, std::string>> candidates;  // path, where it came from (messages)
  if (fs::is_directory(arg, ec)) {
    std::string why;
    if (fs::exists(arg / "rgb.txt", ec))
      throw std::runtime_error(
          "batch: --recordings `" + list_or_dir +
          "` is itself a TUM recording; give the folder that holds recordings, or a list "
          "file naming it (or run it with `graspflow run --stream`)");
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(arg, ec)) entries.push_back(e.path());
    std::sort(entries.begin(), entries.end());
    for (const auto& p : entries) {
      const std::string kind = kind_of(p, &why);
      if (kind.empty())
        out.skipped.emplace_back(p.string(), why);
      else
        out.list.push_back({p.string(), p.filename().string(), kind});
    }
    if (out.list.empty())
      throw std::runtime_error(
          "batch: --recordings `" + list_or_dir + "` holds no recording (" +
          std::to_string(out.skipped.size()) +
          " entries, none a TUM RGB-D folder, .pcd file or folder, ROS 1 .bag or world .json)");
  } else {
    std::ifstream f(arg);
    if (!f)
      throw std::runtime_error("batch: --recordings `" + list_or_dir + "`: no such folder or list file");
    std::string line;
    for (int n = 1; std::getline(f, line); ++n) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
        line.pop_back();
      const auto start = line.find_first_not_of(" \t");
      if (start == std::string::npos || line[start] == '#') continue;
      fs::path p(line.substr(start));
      if (p.is_relative()) p = arg.parent_path() / p;
      std::string why;
      const std::string kind = kind_of(p, &why);
      if (kind.empty())
        throw std::runtime_error(fmt("batch: %s:%d: `%s`: ", list_or_dir.c_str(), n, p.string().c_str()) +
                                 why);
      fs::path name = p.filename().empty() ? p.parent_path().filename() : p.filename();
      out.list.push_back({p.string(), name.string(), kind});
    }
    if (out.list.empty())
      throw std::runtime_error("batch: list file `" + list_or_dir + "` names no recording");
  }
  std::map<std::string, std::string> by_name;
  for (const auto& r : out.list)
    if (auto [it, fresh] = by_name.emplace(r.name, r.path); !fresh)
      throw std::runtime_error("batch: recordings `" + it->second + "` and `" + r.path +
                               "` would both write into the output folder `" + r.name +
                               "`; give one of them another name");
  return out;
}

std::string recording_sha256(const Recording& r) {
  const fs::path p(r.path);
  std::string all = r.kind + "\n";
  if (r.kind == "tum") {
    for (const char* f : {"rgb.txt", "depth.txt", "groundtruth.txt", "camera.json"})
      if (fs::exists(p / f)) all += std::string(f) + " " + file_sha256((p / f).string()) + "\n";
  } else if (r.kind == "pcd") {
    std::vector<std::string> files;
    if (fs::is_directory(p)) {
      for (const auto& e : fs::directory_iterator(p))
        if (e.path().extension() == ".pcd")
          files.push_back(e.path().filename().string() + " " + std::to_string(fs::file_size(e.path())));
    } else {
      files.push_back(p.filename().string() + " " + std::to_string(fs::file_size(p)));
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) all += f + "\n";
  } else {
    all += file_sha256(p.string());
  }
  return sha256_hex(all);
}

Sweep parse_sweep(const std::string& text) {
  const auto eq = text.find('=');
  const std::string example =
      " (e.g. --sweep detect.hue=[[100,130],[170,10]] or --sweep blobs.min_area_px=[150,3000])";
  if (eq == std::string::npos || eq == 0 || text.find('.') > eq)
    throw std::invalid_argument("--sweep " + text + ": expected node.param=[v1,v2,...]" + example);
  Sweep s;
  s.param = text.substr(0, eq);
  Json values;
  try {
    values = Json::parse(text.substr(eq + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("--sweep " + text + ": the values are not a JSON array" + example);
  }
  if (!values.is_array() || values.empty())
    throw std::invalid_argument("--sweep " + text + ": the values must be a non-empty JSON array" + example);
  for (const auto& v : values) s.values.push_back(v);
  return s;
}

std::vector<std::vector<std::string>> combinations(const std::vector<Sweep>& sweeps) {
  std::vector<std::vector<std::string>> out{{}};
  for (const auto& s : sweeps) {
    std::vector<std::vector<std::string>> next;
    for (const auto& prefix : out)
      for (const auto& v : s.values) {
        auto c = prefix;
        c.push_back(s.param + "=" + v.dump());
        next.push_back(std::move(c));
      }
    out = std::move(next);
  }
  return out;
}

Json to_record(const BatchItem& it) {
  return {{"trial", it.trial},     {"recording", it.recording},
          {"kind", it.kind},       {"folder", it.folder},
          {"params", it.params},   {"error", it.error},
          {"frames", it.frames},   {"delivered", it.delivered},
          {"dropped", it.dropped}, {"dropped_reasons", it.dropped_reasons},
          {"outputs", it.outputs}, {"outputs_sha256", it.outputs_sha256}};
}

BatchItem batch_item_from_record(const Json& j) {
  BatchItem it;
  if (!j.is_object() || !j.contains("trial") || !j.at("trial").is_number_integer())
    throw std::runtime_error("record: no integer `trial`");
  it.trial = j.at("trial").get<int>();
  it.recording = text(j, "recording");
  it.kind = text(j, "kind");
  it.folder = text(j, "folder");
  it.error = text(j, "error");
  it.outputs_sha256 = text(j, "outputs_sha256");
  it.frames = u64(j, "frames");
  it.delivered = u64(j, "delivered");
  it.dropped = u64(j, "dropped");
  if (!j.contains("params") || !j.at("params").is_array())
    throw std::runtime_error("record: no array `params`");
  it.params = j.at("params").get<std::vector<std::string>>();
  if (!j.contains("outputs") || !j.at("outputs").is_object())
    throw std::runtime_error("record: no `outputs`");
  it.outputs = j.at("outputs");
  if (!j.contains("dropped_reasons") || !j.at("dropped_reasons").is_object())
    throw std::runtime_error("record: no `dropped_reasons`");
  it.dropped_reasons = j.at("dropped_reasons");
  return it;
}

void add_output_figures(BatchItem& it, const Json& line) {
  for (const auto& [name, v] : line.at("outputs").items()) {
    Json& f = it.outputs[name];
    for (const char* k : {"frames", "elements", "errors"})
      if (!f.contains(k)) f[k] = uint64_t(0);
    if (v.is_null()) continue;
    f["frames"] = f["frames"].get<uint64_t>() + 1;
    auto is_error = [](const Json& e) { return e.is_object() && e.contains("error"); };
    // A list is a JSON array (list<T>), or a sequence type's `items` (blobs, rejections).
    const Json* list = v.is_array()                                                    ? &v
                       : v.is_object() && v.contains("items") && v["items"].is_array() ? &v["items"]
                                                                                       : nullptr;
    if (list) {
      f["elements"] = f["elements"].get<uint64_t>() + list->size();
      f["errors"] =
          f["errors"].get<uint64_t>() + uint64_t(std::count_if(list->begin(), list->end(), is_error));
    } else if (is_error(v)) {
      f["errors"] = f["errors"].get<uint64_t>() + 1;
    }
  }
}

Json BatchReport::to_json() const {
  const int c = combination_count(identity);
  Totals all;
  std::vector<Totals> per(std::size_t(std::max(c, 1)));
  Json rows = Json::array();
  for (const auto& it : items) {
    all.add(it);
    per[std::size_t(it.trial % c)].add(it);
    rows.push_back(to_record(it));
  }
  Json by = Json::array();
  for (std::size_t i = 0; i < per.size(); ++i) {
    Json e = per[i].json();
    e["combination"] = int(i);
    by.push_back(e);
  }
  Json skipped = identity.value("skipped", Json::array());
  Json j{{"command", "batch"},
         {"graph", identity.at("graph").at(0).at("file")},
         {"sets", identity.at("sets")},
         {"sweep", identity.at("sweep")},
         {"recordings", identity.at("recordings").size()},
         {"combinations", c},
         {"skipped", skipped}};
  const Json totals = all.json();
  for (const auto& [k, v] : totals.items()) j[k] = v;
  j["by_combination"] = by;
  j["rows"] = rows;
  return j;
}

std::string BatchReport::csv() const {
  std::vector<std::string> names;
  for (const auto& it : items)
    for (const auto& [n, v] : it.outputs.items())
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  std::sort(names.begin(), names.end());
  auto q = [](std::string s) {
    std::replace(s.begin(), s.end(), '"', '\'');
    return "\"" + s + "\"";
  };
  std::ostringstream o;
  o << "trial,recording,kind,params,folder,frames,delivered,dropped";
  for (const auto& n : names) o << "," << n << "_frames," << n << "_elements," << n << "_errors";
  o << ",outputs_sha256,error\n";
  for (const auto& it : items) {
    std::string params;
    for (const auto& p : it.params) params += (params.empty() ? "" : " ") + p;
    o << it.trial << "," << q(it.recording) << "," << it.kind << "," << q(params) << "," << q(it.folder)
      << "," << it.frames << "," << it.delivered << "," << it.dropped;
    for (const auto& n : names) {
      const Json f = it.outputs.value(n, Json::object());
      o << "," << f.value("frames", 0) << "," << f.value("elements", 0) << "," << f.value("errors", 0);
    }
    o << "," << it.outputs_sha256 << "," << q(it.error) << "\n";
  }
  return o.str();
}

std::string BatchReport::table() const {
  const Json j = to_json();
  std::ostringstream o;
  o << fmt("graspflow batch: %s over %d recordings x %d combinations = %d items, %d failed\n",
           j["graph"].get<std::string>().c_str(), j["recordings"].get<int>(), j["combinations"].get<int>(),
           j["items"].get<int>(), j["failed"].get<int>());
  o << fmt(
      "  frames %llu in, %llu with outputs, %llu dropped\n", (unsigned long long)j["frames"].get<uint64_t>(),
      (unsigned long long)j["delivered"].get<uint64_t>(), (unsigned long long)j["dropped"].get<uint64_t>());
  for (const auto& it : items) {
    o << fmt("  %4d %-28s: ", it.trial, it.folder.c_str());
    if (!it.error.empty()) {
      o << "failed: " << it.error << "\n";
      continue;
    }
    o << fmt("%llu frames, %llu delivered, %llu dropped", (unsigned long long)it.frames,
             (unsigned long long)it.delivered, (unsigned long long)it.dropped);
    for (const auto& [n, f] : it.outputs.items())
      if (f.at("elements").get<uint64_t>() > 0)
        o << fmt("; %s %llu", n.c_str(), (unsigned long long)f.at("elements").get<uint64_t>());
    o << "\n";
  }
  for (const auto& s : j["skipped"])
    o << "  skipped " << s.at("path").get<std::string>() << ": " << s.at("why").get<std::string>() << "\n";
  return o.str();
}

Json BatchReport::timing_json(double wall_s, int threads) const {
  Json per = Json::array();
  for (const auto& it : items)
    per.push_back({{"trial", it.trial}, {"folder", it.folder}, {"wall_s", it.wall_s}});
  return {{"wall_s", wall_s},
          {"threads", threads},
          {"items_per_min", wall_s > 0 ? 60.0 * double(items.size()) / wall_s : 0.0},
          {"items", per}};
}

Json batch_identity(const std::string& graph, const std::string& source, const std::vector<std::string>& sets,
                    const std::vector<Sweep>& sweeps, const Recordings& recs, int items) {
  Json sw = Json::array(), rs = Json::array(), skipped = Json::array();
  for (const auto& s : sweeps) sw.push_back({{"param", s.param}, {"values", s.values}});
  for (const auto& r : recs.list)
    rs.push_back({{"name", r.name}, {"kind", r.kind}, {"sha256", recording_sha256(r)}});
  for (const auto& [path, why] : recs.skipped)
    skipped.push_back({{"path", fs::path(path).filename().string()}, {"why", why}});
  return {{"command", "batch"},
          {"graspflow", "graspflow 0.1.0"},
          {"graph", graph_files_identity(graph)},
          {"source", source},
          {"sets", sets},
          {"sweep", sw},
          {"recordings", rs},
          {"skipped", skipped},
          {"items", items}};
}

BatchReport batch_from_shard(const Shard& s) {
  BatchReport rep;
  rep.identity = s.identity;
  for (std::size_t i = 0; i < s.records.size(); ++i) {
    try {
      rep.items.push_back(batch_item_from_record(s.records[i]));
    } catch (const std::exception& e) {
      throw std::runtime_error("`" + s.dir + "/shard.json`: item " + std::to_string(s.trials[i]) + ": " +
                               e.what());
    }
  }
  return rep;
}

void write_batch_files(const fs::path& out, const BatchReport& rep, const Json& timing, const Shard& shard) {
  Json j = rep.to_json();
  if (shard.shard.count > 1) j["shard"] = shard.shard.str();  // never in a whole run's, nor a merge's
  write_file_atomic((out / "eval.json").string(), j.dump(2) + "\n");
  write_file_atomic((out / "summary.csv").string(), rep.csv());
  write_file_atomic((out / "table.txt").string(), rep.table());
  write_file_atomic((out / "timing.json").string(), timing.dump(2) + "\n");
  write_shard(out.string(), shard);
  std::cerr << "batch: wrote " << (out / "eval.json").string()
            << ", summary.csv, table.txt, timing.json, shard.json\n";
}

}  // namespace gf::cli
