// `graspflow batch GRAPH --recordings LIST|DIR [--set ...] [--sweep node.param=[v1,v2,...]]... --out DIR`:
// one graph over many recordings, and over the cross product of the sweeps.
//
// Recordings: a DIR's entries (sorted by name) that are recordings: folders with rgb.txt/depth.txt (TUM
// RGB-D), folders of .pcd files, .pcd files, .json world files (rendered by sim_source); other entries are
// skipped and listed. A LIST is a text file, one path a line (relative to the list's folder; blank lines and
// lines starting with # are ignored), each of which must be a recording.
//
// Items: recording r (0..R-1) with sweep combination c (0..C-1, the first --sweep varying slowest) is
// item k = r * C + c; each runs as `graspflow run GRAPH --stream REC --set ... --out OUT/<folder>` would,
// folder = the recording's file name, plus /c<c>_<params> under a sweep. A failing item (a recording
// the graph cannot read) is a row with its error; the batch goes on.
//
// Figures of an item (deterministic: no timing): frames in, delivered, dropped (and why), per graph output
// the frames with a value, the elements of list values (a JSON array, or a sequence's `items`: blobs,
// rejections), the entries that are errors, and the SHA-256 of its
// outputs.jsonl (so two runs with equal figures produced the same outputs, byte for byte).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "graspflow/shard.hpp"

namespace gf::cli {

struct Recording {
  std::string path;  // as found or listed
  std::string name;  // its file name: the output folder
  std::string kind;  // tum, pcd, world
};

struct Recordings {
  std::vector<Recording> list;
  std::vector<std::pair<std::string, std::string>> skipped;  // DIR entries that are no recording: path, why
};

// Throws std::runtime_error naming the list line or the entry (and two recordings of one name).
Recordings find_recordings(const std::string& list_or_dir);

// SHA-256 of what identifies a recording without reading every image: a TUM folder's index files
// (rgb.txt, depth.txt, groundtruth.txt, camera.json), a PCD's file names and sizes, a world file's bytes.
std::string recording_sha256(const Recording& r);

struct Sweep {
  std::string param;  // node.param
  std::vector<nlohmann::json> values;
};
// "node.param=[v1,v2,...]" (JSON values); throws std::invalid_argument in the user's words.
Sweep parse_sweep(const std::string& text);
// The cross product as --set assignments, one list per combination (one empty list without sweeps).
std::vector<std::vector<std::string>> combinations(const std::vector<Sweep>& sweeps);

struct BatchItem {
  int trial = 0;
  std::string recording, kind, folder;
  std::vector<std::string> params;  // the combination's assignments
  std::string error;                // non-empty: the item did not run, why
  uint64_t frames = 0, delivered = 0, dropped = 0;
  nlohmann::json dropped_reasons = nlohmann::json::object();  // "node: reason" -> count
  nlohmann::json outputs = nlohmann::json::object();          // name -> {frames, elements, errors}
  std::string outputs_sha256;
  double wall_s = 0;  // timing: not in the record
};

nlohmann::json to_record(const BatchItem& it);
BatchItem batch_item_from_record(const nlohmann::json& j);  // throws std::runtime_error naming the key

// Counts the figures of one item from its outputs.jsonl lines (frame_json of each delivered frame).
void add_output_figures(BatchItem& it, const nlohmann::json& line);

struct BatchReport {
  nlohmann::json identity;  // graph files, sets, sweeps, recordings (shard.hpp)
  std::vector<BatchItem> items;
  nlohmann::json to_json() const;  // eval.json: totals, per combination, per item (deterministic)
  std::string csv() const;         // summary.csv: a row per item
  std::string table() const;       // table.txt
  nlohmann::json timing_json(double wall_s, int threads) const;
};

// What must be equal for batch shards to join: the graph files (with subgraphs), --source, --set, the
// sweeps, the recordings (name, kind, recording_sha256) and the skipped entries, the item count.
nlohmann::json batch_identity(const std::string& graph, const std::string& source,
                              const std::vector<std::string>& sets, const std::vector<Sweep>& sweeps,
                              const Recordings& recs, int items);

// The report a shard's records make (of a joined shard: the unsharded run's).
BatchReport batch_from_shard(const Shard& s);

// OUT/eval.json, summary.csv, table.txt, timing.json, shard.json, each written to a temporary file and
// renamed (the item folders are written by the items).
void write_batch_files(const std::filesystem::path& out, const BatchReport& rep, const nlohmann::json& timing,
                       const Shard& shard);

}  // namespace gf::cli
