// graspflow validate GRAPH...: every error in every graph, or "ok".
#include <iostream>

#include "graspflow/cli.hpp"
#include "graspflow/output_paths.hpp"

namespace gf::cli {
namespace {

Registrar reg(
    "validate", "Check graph files completely: every error at once, with file, JSON pointer and node",
    [](CLI::App& app) -> Action {
      struct Opts {
        std::vector<std::string> graphs, sets;
        std::string out;
        bool json = false, write_anywhere = false;
        PluginOptions plugins;
      };
      auto o = std::make_shared<Opts>();
      app.add_option("graphs", o->graphs, "Graph files")->required()->type_name("GRAPH");
      add_repeatable(app, "--set", o->sets, "Override a param before validating: node.param=VALUE (JSON)");
      app.add_flag("--json", o->json, "Print {file: [errors]} as JSON");
      app.add_option("--out", o->out,
                     "Check the graphs' output paths against this output folder, as `run --out DIR` would "
                     "(default: `" +
                         std::string(kDefaultOutDir) + "` in the working directory)");
      app.add_flag("--allow-write-anywhere", o->write_anywhere,
                   "Accept output paths that are absolute or leave the output folder, as `run` with this "
                   "flag does");
      o->plugins.add_to(app);
      return [o] {
        Runtime rt(o->plugins);
        bool all_ok = true;
        Json out = Json::object();
        for (const auto& g : o->graphs) {
          std::vector<Diagnostic> diags;
          GraphSpec spec = read_graph_file(g, diags);
          for (const auto& s : o->sets) apply_override(spec, s, diags);
          load_plugins(spec, rt.loader, diags);
          validate(spec, rt.registry, diags);
          resolve_read_paths(spec, rt.registry, diags);
          OutputPolicy policy;
          if (!o->out.empty()) policy.root = o->out, policy.root_given = true;
          policy.anywhere = o->write_anywhere;
          confine_outputs(spec, rt.registry, policy, diags);
          all_ok = all_ok && diags.empty();
          if (o->json) {
            Json a = Json::array();
            for (const auto& d : diags)
              a.push_back(
                  {{"file", d.file}, {"pointer", d.pointer}, {"node", d.node}, {"message", d.message}});
            out[g] = a;
          } else if (diags.empty()) {
            std::cout << g << ": ok\n";
          } else {
            std::cout << format(diags);
          }
        }
        if (o->json) std::cout << out.dump(2) << "\n";
        return all_ok ? kOk : kInvalidInput;
      };
    });

}  // namespace
}  // namespace gf::cli
