// graspflow dot GRAPH: Graphviz DOT of a graph, with port names and types on the edges.
#include <iostream>
#include <map>

#include "graspflow/cli.hpp"

namespace gf::cli {
namespace {

std::string q(const std::string& s) {
  std::string r = "\"";
  for (char c : s) r += (c == '"' ? std::string("\\\"") : std::string(1, c));
  return r + "\"";
}

Registrar reg("dot", "Print a graph as Graphviz DOT (ports and types on the edges); pipe into `dot -Tpng`",
              [](CLI::App& app) -> Action {
                struct Opts {
                  std::string graph;
                  PluginOptions plugins;
                };
                auto o = std::make_shared<Opts>();
                app.add_option("graph", o->graph, "Graph file")->required();
                o->plugins.add_to(app);
                app.footer("Example: graspflow dot graphs/top_grasp.json | dot -Tpng -o top_grasp.png");
                return [o] {
                  Runtime rt(o->plugins);
                  std::vector<Diagnostic> diags;
                  GraphSpec spec = read_graph_file(o->graph, diags);
                  load_plugins(spec, rt.loader, diags);
                  validate(spec, rt.registry, diags);
                  if (!diags.empty()) throw ValidationError(diags);
                  std::cout << "digraph " << q(spec.name.empty() ? "graph" : spec.name) << " {\n"
                            << "  rankdir=LR;\n  node [fontname=\"Helvetica\", fontsize=11];\n"
                            << "  edge [fontname=\"Helvetica\", fontsize=9];\n";
                  std::map<std::string, std::string> input_type(spec.inputs.begin(), spec.inputs.end());
                  for (const auto& [name, type] : spec.inputs)
                    std::cout << "  " << q("in:" + name)
                              << " [shape=cds, style=filled, fillcolor=\"#e8f0fe\", label="
                              << q(name + "\\n" + type) << "];\n";
                  for (const auto& n : spec.nodes) {
                    const auto* e = rt.registry.find(n.stage);
                    std::cout << "  " << q(n.id) << " [shape=box, style=\"rounded,filled\", fillcolor="
                              << (e->contract.source     ? "\"#fde7c8\""
                                  : e->contract.stateful ? "\"#f3e5f5\""
                                                         : "\"#eeeeee\"")
                              << ", label=" << q(n.id + "\\n(" + n.stage + ")") << "];\n";
                  }
                  for (const auto& n : spec.nodes) {
                    const auto* e = rt.registry.find(n.stage);
                    for (const auto& [port, ref] : n.in) {
                      auto [id, p] = split_ref(ref);
                      std::string type = e->contract.inputs[std::size_t(e->contract.input_index(port))].type;
                      std::string from = p.empty() ? "in:" + id : id;
                      std::string label = (p.empty() ? "" : p + " -> ") + port + "\\n" + type;
                      std::cout << "  " << q(from) << " -> " << q(n.id) << " [label=" << q(label) << "];\n";
                    }
                  }
                  for (const auto& [name, ref] : spec.outputs) {
                    auto [id, p] = split_ref(ref);
                    std::cout << "  " << q("out:" + name)
                              << " [shape=cds, style=filled, fillcolor=\"#e6f4ea\", label=" << q(name)
                              << "];\n";
                    std::cout << "  " << q(p.empty() ? "in:" + id : id) << " -> " << q("out:" + name)
                              << " [label=" << q(p) << "];\n";
                  }
                  std::cout << "}\n";
                  return kOk;
                };
              });

}  // namespace
}  // namespace gf::cli
