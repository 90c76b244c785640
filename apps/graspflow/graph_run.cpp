#include "graspflow/graph_run.hpp"

#include <filesystem>

#include "graspflow/output_paths.hpp"
#include "graspflow/stream_binding.hpp"

namespace gf::cli {

GraphSpec prepare_graph(const GraphRunOptions& o, Runtime& rt) {
  std::vector<Diagnostic> diags;
  GraphSpec spec = read_graph_file(o.graph, diags);
  load_plugins(spec, rt.loader, diags);
  if (!o.stream.empty() && diags.empty()) bind_stream(spec, o.stream, o.source, rt.loader, diags);
  for (const auto& s : o.sets) apply_override(spec, s, diags);
  validate(spec, rt.registry, diags);
  resolve_read_paths(spec, rt.registry, diags);
  OutputPolicy policy;
  if (!o.out.empty()) policy.root = o.out, policy.root_given = true;
  policy.anywhere = o.write_anywhere;
  confine_outputs(spec, rt.registry, policy, diags);
  if (!diags.empty()) throw ValidationError(diags);
  return spec;
}

namespace {
Json encode(const Packet& p) {
  if (p.empty()) return nullptr;
  const auto* info = TypeRegistry::instance().find(p);
  if (!info) return Json{{"type", port_type_name(p.type())}};
  if (!info->encode) return Json{{"type", info->name}};
  return info->encode(p.raw());
}
}  // namespace

Json frame_json(const Frame& f) {
  Json line{{"frame", f.index}, {"t", double(f.timestamp_ns) * 1e-9}};
  Json outs = Json::object();
  for (std::size_t i = 0; i < f.outputs.size(); ++i) outs[(*f.names)[i]] = encode(f.outputs[i]);
  line["outputs"] = std::move(outs);
  return line;
}

Json run_summary_json(const GraphRunOptions& o, const RunSummary& sum, const Graph& g, int threads) {
  return {{"graph", o.graph},
          {"stream", o.stream},
          {"frames", sum.frames},
          {"delivered", sum.delivered},
          {"dropped", g.profiler().dropped_total()},
          {"interrupted", sum.cancelled},
          {"wall_s", sum.wall_s},
          {"threads", threads},
          {"nodes", g.profiler().to_json()}};
}

std::string dropped_reasons(const Graph& g) {
  std::string why;
  for (const auto& n : g.profiler().stats())
    for (const auto& [r, c] : n.dropped)
      why += (why.empty() ? "" : ", ") + n.node + ": " + r + " " + std::to_string(c);
  return why.empty() ? "" : " (" + why + ")";
}

}  // namespace gf::cli
