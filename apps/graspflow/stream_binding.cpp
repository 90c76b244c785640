#include "graspflow/stream_binding.hpp"

#include <filesystem>

namespace fs = std::filesystem;

namespace gf::cli {

std::string pick_source(const std::string& path, std::vector<Diagnostic>& diags) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    if (fs::exists(fs::path(path) / "rgb.txt", ec) || fs::exists(fs::path(path) / "depth.txt", ec))
      return "tum_source";
    for (const auto& e : fs::directory_iterator(path, ec))
      if (e.path().extension() == ".pcd") return "pcd_source";
    diags.push_back(
        {path, "--stream", "", "folder holds neither rgb.txt/depth.txt (TUM RGB-D) nor .pcd files"});
    return "";
  }
  if (!fs::exists(path, ec)) {
    diags.push_back({path, "--stream", "", "no such file or folder"});
    return "";
  }
  auto ext = fs::path(path).extension().string();
  if (ext == ".pcd") return "pcd_source";
  if (ext == ".json") return "sim_source";
  if (ext == ".bag") return "rosbag_source";
  diags.push_back(
      {path, "--stream", "",
       "cannot tell what this is: expected a TUM RGB-D folder, a .pcd file or folder, a ROS 1 .bag, or a "
       "world .json; "
       "name the source with --source STAGE"});
  return "";
}

void bind_stream(GraphSpec& spec, const std::string& path, const std::string& source_stage,
                 PluginLoader& loader, std::vector<Diagnostic>& diags) {
  const Registry& reg = loader.registry();
  for (const auto& n : spec.nodes)
    if (const auto* e = reg.find(n.stage); e && e->contract.source) {
      diags.push_back(
          {spec.file, n.pointer, n.id, "graph has a source node of its own; run it without --stream"});
      return;
    }
  std::string stage = source_stage.empty() ? pick_source(path, diags) : source_stage;
  if (stage.empty()) return;
  for (const char* plugin : {"io", "sim", "ros"}) {
    if (reg.find(stage) && reg.find("sync")) break;
    if (!loader.find(plugin).empty()) {
      try {
        loader.load(plugin);
      } catch (const PluginError& e) {
        diags.push_back({"", "--stream", "", e.what()});
      }
    }
  }
  const StageEntry* src = reg.find(stage);
  if (!src || !src->contract.source) {
    diags.push_back({"", "--source", "",
                     "`" + stage + "` is not a source stage; " +
                         suggest(
                             stage,
                             [&] {
                               std::vector<std::string> v;
                               for (const auto& [n, e] : reg.entries())
                                 if (e.contract.source) v.push_back(n);
                               return v;
                             }(),
                             "source stages")});
    return;
  }
  NodeSpec s;
  s.id = "source";
  s.stage = stage;
  s.pointer = "--stream";
  if (src->contract.param("path")) s.params["path"] = path;
  std::vector<NodeSpec> front{s};

  const StageEntry* sync = reg.find("sync");
  bool use_sync = sync && src->contract.output_index("rgb") >= 0 && src->contract.output_index("depth") >= 0;
  if (use_sync) {
    NodeSpec y;
    y.id = "sync";
    y.stage = "sync";
    y.pointer = "--stream";
    for (const auto& in : sync->contract.inputs)
      if (src->contract.output_index(in.name) >= 0) y.in.emplace_back(in.name, "source." + in.name);
    front.push_back(y);
  }
  auto provider = [&](const std::string& name) -> std::string {
    if (use_sync && sync->contract.output_index(name) >= 0) return "sync." + name;
    if (src->contract.output_index(name) >= 0) return "source." + name;
    return "";
  };
  std::map<std::string, std::string> rewire;
  for (std::size_t i = 0; i < spec.inputs.size(); ++i) {
    const auto& [name, type] = spec.inputs[i];
    std::string p = provider(name);
    if (p.empty()) {
      diags.push_back({spec.file, "/inputs/" + name, "",
                       "graph input `" + name + "` (" + type + ") is not provided by source `" + stage +
                           "`; " + suggest(name, src->contract.output_names(), "outputs of " + stage)});
      continue;
    }
    rewire[name] = p;
  }
  for (auto& n : spec.nodes)
    for (auto& [port, ref] : n.in)
      if (auto it = rewire.find(ref); it != rewire.end()) ref = it->second;
  for (auto& [name, ref] : spec.outputs)
    if (auto it = rewire.find(ref); it != rewire.end()) ref = it->second;
  spec.inputs.clear();
  spec.nodes.insert(spec.nodes.begin(), front.begin(), front.end());
}

}  // namespace gf::cli
