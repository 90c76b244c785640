#include "graspflow/core/graph.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "graspflow/core/plugin.hpp"
#include "graspflow/core/type_registry.hpp"

namespace gf {

namespace {

std::string escape_pointer(const std::string& key) {
  std::string s;
  for (char c : key) {
    if (c == '~')
      s += "~0";
    else if (c == '/')
      s += "~1";
    else
      s += c;
  }
  return s;
}

std::string type_of(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

bool valid_id(const std::string& id) {
  if (id.empty()) return false;
  for (char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

// Tracks the JSON pointer while nlohmann's SAX-like callback walks the document, to report duplicate keys
// (which nlohmann would otherwise silently collapse to the last one).
struct DuplicateKeyFinder {
  struct Level {
    bool array = false;
    std::size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };
  std::vector<Level> stack;
  std::vector<std::pair<std::string, std::string>> dups;  // (pointer of object, key)

  std::string pointer(std::size_t depth) const {
    std::string p;
    for (std::size_t i = 0; i < depth && i < stack.size(); ++i) {
      if (i + 1 >= stack.size() && depth == stack.size()) break;
      const auto& l = stack[i];
      p += "/" + (l.array ? std::to_string(l.index) : escape_pointer(l.key));
    }
    return p;
  }
  void element_done() {
    if (!stack.empty() && stack.back().array) ++stack.back().index;
  }
  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    using E = Json::parse_event_t;
    switch (event) {
      case E::object_start:
        stack.push_back({false, 0, {}, {}});
        break;
      case E::array_start:
        stack.push_back({true, 0, {}, {}});
        break;
      case E::key: {
        auto& l = stack.back();
        l.key = parsed.get<std::string>();
        if (!l.keys.insert(l.key).second) {
          std::string p;
          for (std::size_t i = 0; i + 1 < stack.size(); ++i)
            p += "/" + (stack[i].array ? std::to_string(stack[i].index) : escape_pointer(stack[i].key));
          dups.emplace_back(p, l.key);
        }
        break;
      }
      case E::object_end:
      case E::array_end:
        stack.pop_back();
        element_done();
        break;
      case E::value:
        element_done();
        break;
    }
    return true;
  }
};

std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t byte) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n')
      ++line, col = 1;
    else
      ++col;
  }
  return {line, col};
}

const std::vector<std::string> kTopKeys = {"name",    "doc",      "plugins",       "inputs", "nodes",
                                           "outputs", "on_error", "max_in_flight", "params"};
const std::vector<std::string> kNodeKeys = {"id", "stage", "params", "in", "doc", "graph", "map"};

}  // namespace

const NodeSpec* GraphSpec::node(const std::string& id) const {
  for (const auto& n : nodes)
    if (n.id == id) return &n;
  return nullptr;
}
NodeSpec* GraphSpec::node(const std::string& id) {
  for (auto& n : nodes)
    if (n.id == id) return &n;
  return nullptr;
}

std::pair<std::string, std::string> split_ref(const std::string& ref) {
  auto dot = ref.find('.');
  if (dot == std::string::npos) return {ref, ""};
  return {ref.substr(0, dot), ref.substr(dot + 1)};
}

GraphSpec parse_graph(const std::string& text, const std::string& file, std::vector<Diagnostic>& diags) {
  DuplicateKeyFinder finder;
  Json doc;
  try {
    doc = Json::parse(text, std::ref(finder), /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const Json::parse_error& e) {
    auto [line, col] = line_column(text, e.byte == 0 ? 0 : e.byte - 1);
    std::string what = e.what();
    if (auto p = what.find("syntax error"); p != std::string::npos) what = what.substr(p);
    diags.push_back(
        {file, "", "",
         "not valid JSON at line " + std::to_string(line) + ", column " + std::to_string(col) + ": " + what});
    GraphSpec s;
    s.file = file;
    return s;
  } catch (const Json::exception& e) {  // e.g. out_of_range 406: a number too large for a double
    std::string what = e.what();
    if (auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    diags.push_back({file, "", "", "not valid JSON: " + what});
    GraphSpec s;
    s.file = file;
    return s;
  }
  for (const auto& [ptr, key] : finder.dups) {
    std::string node;
    std::string msg = "key `" + key + "` appears twice in this object; only one is allowed";
    if (ptr.size() > 7 && ptr.rfind("/nodes/", 0) == 0) {
      if (ptr.size() > 3 && ptr.substr(ptr.size() - 3) == "/in")
        msg = "input `" + key + "` is connected twice; an input takes exactly one source";
    }
    diags.push_back({file, ptr + "/" + escape_pointer(key), node, msg});
  }
  return parse_graph_json(doc, file, diags);
}

GraphSpec parse_graph_json(const Json& doc, const std::string& file, std::vector<Diagnostic>& diags) {
  GraphSpec s;
  s.file = file;
  auto err = [&](std::string ptr, std::string node, std::string msg) {
    diags.push_back({file, std::move(ptr), std::move(node), std::move(msg)});
  };
  if (!doc.is_object()) {
    err("", "", "a graph must be a JSON object, got " + type_of(doc));
    return s;
  }
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (std::find(kTopKeys.begin(), kTopKeys.end(), it.key()) == kTopKeys.end())
      err("/" + escape_pointer(it.key()), "",
          "unknown key `" + it.key() + "`; " + suggest(it.key(), kTopKeys, "graph keys"));

  auto get_string = [&](const char* key, std::string& out) {
    if (!doc.contains(key)) return;
    if (doc[key].is_string())
      out = doc[key].get<std::string>();
    else
      err(std::string("/") + key, "",
          std::string("`") + key + "` must be a string, got " + type_of(doc[key]));
  };
  get_string("name", s.name);
  get_string("doc", s.doc);

  if (doc.contains("plugins")) {
    const auto& p = doc["plugins"];
    if (!p.is_array())
      err("/plugins", "", "`plugins` must be an array of plugin names, got " + type_of(p));
    else
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (p[i].is_string())
          s.plugins.push_back(p[i].get<std::string>());
        else
          err("/plugins/" + std::to_string(i), "", "a plugin name must be a string, got " + type_of(p[i]));
      }
  }

  auto read_map = [&](const char* key, std::vector<std::pair<std::string, std::string>>& out,
                      const char* what) {
    if (!doc.contains(key)) return;
    const auto& m = doc[key];
    if (!m.is_object()) {
      err(std::string("/") + key, "",
          std::string("`") + key + "` must be an object of " + what + ", got " + type_of(m));
      return;
    }
    for (auto it = m.begin(); it != m.end(); ++it) {
      if (it.value().is_string())
        out.emplace_back(it.key(), it.value().get<std::string>());
      else
        err(std::string("/") + key + "/" + escape_pointer(it.key()), "",
            std::string("`") + it.key() + "` must be a string (" + what + "), got " + type_of(it.value()));
    }
  };
  read_map("inputs", s.inputs, "input name -> port type");
  read_map("outputs", s.outputs, "output name -> \"node.port\"");
  read_map("params", s.params, "exposed param name -> \"node.param\"");

  if (doc.contains("on_error")) {
    const auto& v = doc["on_error"];
    if (v == "stop")
      s.on_error = ErrorPolicy::Stop;
    else if (v == "skip_frame")
      s.on_error = ErrorPolicy::SkipFrame;
    else
      err("/on_error", "", "`on_error` must be \"stop\" or \"skip_frame\", got " + v.dump());
  }
  if (doc.contains("max_in_flight")) {
    const auto& v = doc["max_in_flight"];
    if (v.is_number_integer() && v.get<long long>() >= 1 && v.get<long long>() <= 1024)
      s.max_in_flight = v.get<int>();
    else
      err("/max_in_flight", "", "`max_in_flight` must be an integer in [1, 1024], got " + v.dump());
  }

  if (!doc.contains("nodes")) {
    err("/nodes", "", "a graph needs a `nodes` array");
    return s;
  }
  const auto& nodes = doc["nodes"];
  if (!nodes.is_array()) {
    err("/nodes", "", "`nodes` must be an array of node objects, got " + type_of(nodes));
    return s;
  }
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::string ptr = "/nodes/" + std::to_string(i);
    const auto& n = nodes[i];
    if (!n.is_object()) {
      err(ptr, "", "a node must be an object with `id`, `stage`, `params`, `in`, got " + type_of(n));
      continue;
    }
    NodeSpec ns;
    ns.pointer = ptr;
    if (!n.contains("id"))
      err(ptr, "", "node has no `id`");
    else if (!n["id"].is_string())
      err(ptr + "/id", "", "`id` must be a string, got " + type_of(n["id"]));
    else {
      ns.id = n["id"].get<std::string>();
      if (!valid_id(ns.id))
        err(ptr + "/id", ns.id,
            "node id `" + ns.id + "` must be non-empty and use only letters, digits, `_`, `-`");
    }
    for (auto it = n.begin(); it != n.end(); ++it)
      if (std::find(kNodeKeys.begin(), kNodeKeys.end(), it.key()) == kNodeKeys.end())
        err(ptr + "/" + escape_pointer(it.key()), ns.id,
            "unknown key `" + it.key() + "`; " + suggest(it.key(), kNodeKeys, "node keys"));
    if (n.contains("stage") && n.contains("graph"))
      err(ptr + "/graph", ns.id, "a node runs a `stage` or a subgraph file (`graph`), not both");
    else if (n.contains("graph")) {
      if (!n["graph"].is_string() || n["graph"].get<std::string>().empty())
        err(ptr + "/graph", ns.id,
            "`graph` must be a subgraph file path (relative to this file), got " + n["graph"].dump());
      else
        ns.graph = n["graph"].get<std::string>();
    } else if (!n.contains("stage"))
      err(ptr, ns.id, "node has no `stage` (a stage name) or `graph` (a subgraph file)");
    else if (!n["stage"].is_string())
      err(ptr + "/stage", ns.id, "`stage` must be a string, got " + type_of(n["stage"]));
    else
      ns.stage = n["stage"].get<std::string>();
    if (n.contains("map")) {
      const auto& m = n["map"];
      if (!m.is_object() || m.size() != 1 || !m.begin().value().is_string())
        err(ptr + "/map", ns.id,
            "`map` must be an object with one entry, body input port -> list source (e.g. {\"blobs\": "
            "\"detect.blobs\"}), got " +
                m.dump());
      else
        ns.map.emplace_back(m.begin().key(), m.begin().value().get<std::string>());
    }
    if (n.contains("params")) {
      if (n["params"].is_object())
        ns.params = n["params"];
      else
        err(ptr + "/params", ns.id, "`params` must be an object, got " + type_of(n["params"]));
    }
    if (n.contains("in")) {
      const auto& in = n["in"];
      if (!in.is_object())
        err(ptr + "/in", ns.id, "`in` must be an object of port -> source, got " + type_of(in));
      else
        for (auto it = in.begin(); it != in.end(); ++it) {
          if (it.value().is_string())
            ns.in.emplace_back(it.key(), it.value().get<std::string>());
          else
            err(ptr + "/in/" + escape_pointer(it.key()), ns.id,
                "source of input `" + it.key() + "` must be a string (\"input\" or \"node.port\"), got " +
                    type_of(it.value()));
        }
    }
    s.nodes.push_back(std::move(ns));
  }
  return s;
}

namespace {

namespace fs = std::filesystem;

GraphSpec read_one(const std::string& path, std::vector<Diagnostic>& diags) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    diags.push_back({path, "", "", "cannot read graph file: no such file"});
    GraphSpec s;
    s.file = path;
    return s;
  }
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  if (!f.good() && !f.eof()) {
    diags.push_back({path, "", "", "cannot read graph file"});
    GraphSpec s;
    s.file = path;
    return s;
  }
  return parse_graph(ss.str(), path, diags);
}

// `p` lies in folder `root` or below it (both absolute and normal).
bool within(const fs::path& p, fs::path root) {
  if (root.filename().empty()) root = root.parent_path();
  auto r = root.begin(), q = p.begin();
  for (; r != root.end(); ++r, ++q)
    if (q == p.end() || *q != *r) return false;
  return true;
}

// A problem found in a subgraph, reported at the node that names it: the chain is in the message.
void wrap(const GraphSpec& spec, const NodeSpec& n, const std::vector<Diagnostic>& inner,
          std::vector<Diagnostic>& diags) {
  for (const auto& d : inner) diags.push_back({spec.file, n.pointer + "/graph", n.id, "-> " + d.str()});
}

struct Tree {
  fs::path root;                   // absolute, normal: the folder of the top graph file
  fs::path root_real;              // the same with symbolic links resolved
  std::vector<fs::path> real;      // the files being read, outermost first (cycle check)
  std::vector<std::string> shown;  // the same as the user named them
};

void read_tree(GraphSpec& spec, Tree& t, std::vector<Diagnostic>& diags) {
  const fs::path dir = fs::path(spec.file).parent_path();
  for (auto& n : spec.nodes) {
    if (n.graph.empty()) continue;
    auto fail = [&](const std::string& msg) {
      diags.push_back({spec.file, n.pointer + "/graph", n.id, msg});
    };
    const fs::path rel(n.graph);
    const std::string shown = (dir / rel).lexically_normal().string();
    if (rel.is_absolute()) {
      fail("subgraph path `" + n.graph +
           "` is absolute; a subgraph path is relative to the file that names it");
      continue;
    }
    std::error_code ec;
    const fs::path abs = fs::absolute(dir / rel, ec).lexically_normal();
    if (!within(abs, t.root)) {
      fail("subgraph path `" + n.graph + "` leads out of `" + t.root.string() +
           "` (the folder of the top graph file); subgraph files must lie in that folder or below it");
      continue;
    }
    if (!fs::is_regular_file(abs, ec)) {
      fail("subgraph file `" + n.graph + "` not found (looked for `" + shown + "`)");
      continue;
    }
    const fs::path real = fs::weakly_canonical(abs, ec);
    if (ec || !within(real, t.root_real)) {
      fail("subgraph path `" + n.graph + "` goes through a symbolic link to `" + real.string() +
           "`, out of `" + t.root.string() + "` (the folder of the top graph file)");
      continue;
    }
    if (auto it = std::find(t.real.begin(), t.real.end(), real); it != t.real.end()) {
      std::string chain;
      for (auto k = std::size_t(it - t.real.begin()); k < t.shown.size(); ++k) chain += t.shown[k] + " -> ";
      fail("subgraph cycle: " + chain + shown + "; a graph cannot include itself");
      continue;
    }
    std::vector<Diagnostic> inner;
    auto sub = std::make_shared<GraphSpec>(read_one(shown, inner));
    t.real.push_back(real);
    t.shown.push_back(shown);
    read_tree(*sub, t, inner);
    t.real.pop_back();
    t.shown.pop_back();
    wrap(spec, n, inner, diags);
    if (inner.empty()) n.sub = std::move(sub);
  }
}

}  // namespace

void read_subgraphs(GraphSpec& spec, std::vector<Diagnostic>& diags) {
  Tree t;
  std::error_code ec;
  t.root = fs::absolute(fs::path(spec.file).parent_path(), ec).lexically_normal();
  if (t.root.filename().empty()) t.root = t.root.parent_path();
  t.root_real = fs::weakly_canonical(t.root, ec);
  fs::path self = fs::absolute(spec.file, ec).lexically_normal();
  t.real.push_back(fs::weakly_canonical(self, ec));
  t.shown.push_back(spec.file);
  read_tree(spec, t, diags);
}

GraphSpec read_graph_file(const std::string& path, std::vector<Diagnostic>& diags) {
  GraphSpec s = read_one(path, diags);
  read_subgraphs(s, diags);
  return s;
}

void apply_override(GraphSpec& spec, const std::string& a, std::vector<Diagnostic>& diags) {
  const std::string where = "--set " + a;
  auto eq = a.find('=');
  auto [id, param] = split_ref(eq == std::string::npos ? a : a.substr(0, eq));
  if (eq == std::string::npos || param.empty() || id.empty()) {
    diags.push_back({spec.file, where, "", "expected node.param=VALUE, e.g. --set red.hue=[170,10]"});
    return;
  }
  NodeSpec* n = spec.node(id);
  if (!n) {
    std::vector<std::string> ids;
    for (const auto& x : spec.nodes) ids.push_back(x.id);
    diags.push_back(
        {spec.file, where, "", "no node `" + id + "`; " + suggest(id, ids, "nodes of this graph")});
    return;
  }
  std::string text = a.substr(eq + 1);
  Json value = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;  // a bare word is a string
  n->params[param] = value;
  n->param_origin[param] = where;
}

namespace {

// The short names of the libgraspflow_<name>.so files in the loader's search path, sorted.
std::vector<std::string> plugins_found(const PluginLoader& loader) {
  std::vector<std::string> available;
  for (const auto& dir : loader.search_path()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) continue;
    for (const auto& f : std::filesystem::directory_iterator(dir, ec)) {
      std::string fn = f.path().filename().string();
      if (fn.rfind("libgraspflow_", 0) == 0 && fn.size() > 16 && fn.substr(fn.size() - 3) == ".so")
        available.push_back(fn.substr(13, fn.size() - 16));
    }
  }
  std::sort(available.begin(), available.end());
  available.erase(std::unique(available.begin(), available.end()), available.end());
  return available;
}

// Graph files are data: a `plugins` entry is a short name looked up on the search path, never a file.
// Returns why `name` is not one, or "".
std::string not_a_plugin_name(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name.find('/') != std::string::npos || name.find('\\') != std::string::npos) return "is a path";
  if (name.find("..") != std::string::npos) return "contains `..`";
  for (char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'))
      return "has characters outside [a-z0-9_]";
  return "";
}

}  // namespace

void load_plugins(const GraphSpec& spec, PluginLoader& loader, std::vector<Diagnostic>& diags) {
  for (std::size_t i = 0; i < spec.plugins.size(); ++i) {
    const auto& name = spec.plugins[i];
    const std::string ptr = "/plugins/" + std::to_string(i);
    if (auto why = not_a_plugin_name(name); !why.empty()) {
      std::string found;
      for (const auto& p : plugins_found(loader)) found += (found.empty() ? "" : ", ") + p;
      diags.push_back({spec.file, ptr, "",
                       "plugin name `" + name + "` " + why +
                           "; a graph names plugins by their short name ([a-z0-9_]) on the plugin search "
                           "path, plugins found: " +
                           (found.empty() ? "(none)" : found) +
                           " (a plugin file is loaded from the command line only: --plugin-file PATH)"});
      continue;
    }
    if (loader.loaded().count(name)) continue;
    try {
      loader.load(name);
    } catch (const PluginError& e) {
      std::string msg = e.what();
      if (loader.find(name).empty())
        msg = "unknown plugin `" + name + "`; " + suggest(name, plugins_found(loader), "plugins found") +
              "\n  " + msg;
      diags.push_back({spec.file, ptr, "", msg});
    }
  }
  for (const auto& n : spec.nodes)  // subgraph files name their own plugins
    if (n.sub) {
      std::vector<Diagnostic> inner;
      load_plugins(*n.sub, loader, inner);
      wrap(spec, n, inner, diags);
    }
}

namespace {

std::shared_ptr<const Contract> borrow(const Contract& c) {
  return std::shared_ptr<const Contract>(std::shared_ptr<const Contract>(), &c);  // non-owning
}

std::string file_name(const std::string& file) {
  return std::filesystem::path(file).filename().string();
}

}  // namespace

std::shared_ptr<const Contract> graph_contract(const GraphSpec& spec, const Registry& registry) {
  auto c = std::make_shared<Contract>(file_name(spec.file), spec.doc);
  std::map<std::string, std::string> inputs(spec.inputs.begin(), spec.inputs.end());
  for (const auto& [name, type] : spec.inputs) c->input(name, type, "input of " + c->name);
  std::map<std::string, std::shared_ptr<const Contract>> contracts;
  auto contract_of = [&](const std::string& id) -> std::shared_ptr<const Contract> {
    if (auto it = contracts.find(id); it != contracts.end()) return it->second;
    const NodeSpec* n = spec.node(id);
    auto k = n ? node_contract(*n, registry) : nullptr;
    contracts[id] = k;
    return k;
  };
  for (const auto& [name, ref] : spec.outputs) {
    auto [id, port] = split_ref(ref);
    std::string type;
    if (port.empty()) {
      if (!inputs.count(id)) return nullptr;
      type = inputs[id];
    } else {
      auto k = contract_of(id);
      int o = k ? k->output_index(port) : -1;
      if (o < 0) return nullptr;
      type = k->outputs[std::size_t(o)].type;
    }
    c->output(name, type, "output of " + c->name + " (" + ref + ")");
  }
  // An input is optional when every inner node that reads it takes it as optional (a pose the stages can
  // do without); one mapped over, or passed straight to an output, is required.
  for (auto& in : c->inputs) {
    bool used = false, optional = true;
    for (const auto& n : spec.nodes) {
      for (const auto& [port, ref] : n.in) {
        if (ref != in.name) continue;
        used = true;
        auto k = contract_of(n.id);
        const int i = k ? k->input_index(port) : -1;
        optional = optional && i >= 0 && k->inputs[std::size_t(i)].optional;
      }
      for (const auto& m : n.map) optional = optional && m.second != in.name;
    }
    for (const auto& o : spec.outputs) optional = optional && o.second != in.name;
    in.optional = used && optional;
  }
  for (const auto& [name, target] : spec.params) {
    auto [id, param] = split_ref(target);
    auto k = contract_of(id);
    const ParamSpec* p = k ? k->param(param) : nullptr;
    if (!p) return nullptr;
    ParamSpec e = *p;
    e.name = name;
    if (const NodeSpec* n = spec.node(id); n->params.contains(param)) e.default_value = n->params[param];
    e.doc = p->doc + " (" + target + ")";
    c->params.push_back(std::move(e));
  }
  for (const auto& n : spec.nodes) {
    auto k = contract_of(n.id);
    if (!k) return nullptr;
    c->stateful = c->stateful || k->stateful;
    c->source = c->source || k->source;
  }
  return c;
}

std::shared_ptr<const Contract> node_contract(const NodeSpec& n, const Registry& registry) {
  std::shared_ptr<const Contract> body;
  if (!n.graph.empty())
    body = n.sub ? graph_contract(*n.sub, registry) : nullptr;
  else if (const StageEntry* e = n.stage.empty() ? nullptr : registry.find(n.stage))
    body = borrow(e->contract);
  if (!body || n.map.empty()) return body;
  auto c = std::make_shared<Contract>(*body);
  c->name = "map of " + body->name;
  c->stateful = c->source = false;
  const auto& [port, source] = n.map.front();
  int i = body->input_index(port);
  if (i < 0) return nullptr;
  c->inputs[std::size_t(i)].type = "list<" + body->inputs[std::size_t(i)].type + ">";
  c->inputs[std::size_t(i)].optional = false;
  for (auto& o : c->outputs) o.type = "list<" + o.type + ">";
  return c;
}

void validate(const GraphSpec& spec, const Registry& registry, std::vector<Diagnostic>& diags) {
  auto err = [&](std::string ptr, std::string node, std::string msg) {
    diags.push_back({spec.file, std::move(ptr), std::move(node), std::move(msg)});
  };
  const auto& types = TypeRegistry::instance();

  std::map<std::string, std::string> inputs;  // graph input -> type
  std::vector<std::string> input_names;
  for (const auto& [name, type] : spec.inputs) {
    const std::string ptr = "/inputs/" + escape_pointer(name);
    if (!valid_id(name)) err(ptr, "", "input name `" + name + "` must use only letters, digits, `_`, `-`");
    if (!types.find(type))
      err(ptr, "",
          "unknown port type `" + type + "`; " +
              suggest(type, types.names(), "port types (and list<T> of each)"));
    inputs[name] = type;
    input_names.push_back(name);
  }

  // Ids first, so that references can be checked against all of them.
  std::map<std::string, const NodeSpec*> by_id;
  std::vector<std::string> ids;
  for (const auto& n : spec.nodes) {
    if (n.id.empty()) continue;
    if (by_id.count(n.id)) {
      err(n.pointer + "/id", n.id,
          "duplicate node id `" + n.id + "` (first used at " + by_id[n.id]->pointer + ")");
      continue;
    }
    if (inputs.count(n.id))
      err(n.pointer + "/id", n.id, "node id `" + n.id + "` is also the name of a graph input");
    by_id[n.id] = &n;
    ids.push_back(n.id);
  }

  // Each node's contract: its stage's, or (after validating the subgraph file it names) the subgraph's.
  // Null when it cannot be derived; the reason is reported once, at the node.
  std::map<const NodeSpec*, std::shared_ptr<const Contract>> contracts;
  for (const auto& n : spec.nodes) {
    std::shared_ptr<const Contract> c;
    if (!n.graph.empty()) {
      if (n.sub) {
        std::vector<Diagnostic> inner;
        validate(*n.sub, registry, inner);
        wrap(spec, n, inner, diags);
        if (inner.empty()) c = node_contract(n, registry);
      }
    } else if (!n.stage.empty()) {
      if (!registry.find(n.stage))
        err(n.pointer + "/stage", n.id,
            "unknown stage `" + n.stage + "`; " +
                suggest(n.stage, registry.names(), "stages of the loaded plugins"));
      else
        c = node_contract(n, registry);
    }
    if (!c && !n.map.empty() && (n.sub || registry.find(n.stage))) {
      const std::string& port = n.map.front().first;
      auto body = n.sub ? graph_contract(*n.sub, registry) : borrow(registry.find(n.stage)->contract);
      if (body)
        err(n.pointer + "/map/" + escape_pointer(port), n.id,
            "unknown input port `" + port + "` to map over; " +
                suggest(port, body->input_names(), "ports of " + body->name));
    }
    contracts[&n] = c;
  }
  auto contract_of = [&](const NodeSpec& n) -> const Contract* { return contracts[&n].get(); };

  // The type of a reference ("input" or "node.port"), or "" after reporting why it is wrong.
  auto resolve = [&](const std::string& ref, const std::string& ptr, const std::string& node) -> std::string {
    auto [id, port] = split_ref(ref);
    if (port.empty()) {
      if (inputs.count(id)) return inputs[id];
      std::string hint =
          by_id.count(id) ? " (`" + id + "` is a node: name one of its ports, `" + id + ".PORT`)" : "";
      err(ptr, node,
          "`" + ref + "` is not a graph input" + hint + "; " + suggest(id, input_names, "graph inputs"));
      return "";
    }
    auto it = by_id.find(id);
    if (it == by_id.end()) {
      err(ptr, node, "`" + ref + "` names no node `" + id + "`; " + suggest(id, ids, "nodes"));
      return "";
    }
    const Contract* c = contract_of(*it->second);
    if (!c) return "";  // the unknown stage or the broken subgraph is reported at its node
    int o = c->output_index(port);
    if (o < 0) {
      err(ptr, node,
          "node `" + id + "` (" + c->name + ") has no output `" + port + "`; " +
              suggest(port, c->output_names(), "outputs of " + c->name));
      return "";
    }
    return c->outputs[std::size_t(o)].type;
  };

  std::map<std::string, std::vector<std::string>> edges;  // node -> upstream nodes
  for (const auto& n : spec.nodes) {
    const Contract* cp = contract_of(n);
    if (!cp) {
      for (const auto& [port, ref] : n.in) {  // still check references so every error shows at once
        auto [id, p] = split_ref(ref);
        if (!p.empty() && by_id.count(id)) edges[n.id].push_back(id);
      }
      for (const auto& [port, ref] : n.map) {
        auto [id, p] = split_ref(ref);
        if (!p.empty() && by_id.count(id)) edges[n.id].push_back(id);
      }
      continue;
    }
    const Contract& c = *cp;
    std::set<std::string> connected;
    // Map: the body runs once per element of the list source; each element goes to the mapped port.
    if (!n.map.empty()) {
      const auto& [port, ref] = n.map.front();
      const std::string ptr = n.pointer + "/map/" + escape_pointer(port);
      auto body = n.sub ? graph_contract(*n.sub, registry) : borrow(registry.find(n.stage)->contract);
      if (body->source || body->stateful)
        err(n.pointer + (n.sub ? "/graph" : "/stage"), n.id,
            "a map runs its body on many elements at once, so the body cannot hold a " +
                std::string(body->source ? "source" : "stateful stage") + " (" + body->name + ")");
      connected.insert(port);
      auto [id, p] = split_ref(ref);
      if (!p.empty() && by_id.count(id)) edges[n.id].push_back(id);
      const std::string want = body->inputs[std::size_t(body->input_index(port))].type;
      std::string t = resolve(ref, ptr, n.id);
      const PortTypeInfo* info = t.empty() ? nullptr : types.find(t);
      if (!t.empty() && (!info || info->element.empty()))
        err(ptr, n.id,
            "cannot map over `" + ref + "`: it is `" + t +
                "`, not a list (lists: `list<T>` and sequence types such as `blobs`)");
      else if (info && info->element != want)
        err(ptr, n.id,
            "element type mismatch: port `" + port + "` of " + body->name + " takes `" + want + "`, but `" +
                ref + "` is `" + t + "`, a list of `" + info->element + "`");
      for (const auto& o : c.outputs)
        if (!types.find(o.type))
          err(n.pointer, n.id,
              "output `" + o.name + "` of " + body->name + " has no list form `" + o.type +
                  "` (its port type has no JSON encoder)");
      for (const auto& [q, r] : n.in)
        if (q == port)
          err(n.pointer + "/in/" + escape_pointer(q), n.id,
              "port `" + q + "` is mapped over (`map`), so it cannot also be connected in `in`");
    }
    // Params.
    for (auto it = n.params.begin(); it != n.params.end(); ++it) {
      auto origin = n.param_origin.find(it.key());
      const std::string ptr =
          origin != n.param_origin.end() ? origin->second : n.pointer + "/params/" + escape_pointer(it.key());
      const ParamSpec* p = c.param(it.key());
      if (!p && !n.graph.empty()) {
        err(ptr, n.id,
            "param `" + it.key() + "` is not exposed by subgraph `" + n.graph + "`; " +
                suggest(it.key(), c.param_names(), "exposed params") +
                " (a subgraph file exposes params in its top-level \"params\": {\"name\": \"node.param\"})");
        continue;
      }
      if (!p) {
        err(ptr, n.id,
            "unknown param `" + it.key() + "` of " + c.name + "; " +
                suggest(it.key(), c.param_names(), "params of " + c.name));
        continue;
      }
      if (auto why = p->check(it.value()); !why.empty()) err(ptr, n.id, "param `" + p->name + "`: " + why);
    }
    // Inputs.
    for (const auto& [port, ref] : n.in) {
      const std::string ptr = n.pointer + "/in/" + escape_pointer(port);
      int i = c.input_index(port);
      if (i < 0) {
        err(ptr, n.id,
            "unknown input port `" + port + "`; " + suggest(port, c.input_names(), "ports of " + c.name));
        continue;
      }
      if (connected.count(port)) continue;  // mapped: reported above
      connected.insert(port);
      auto [id, p] = split_ref(ref);
      if (!p.empty() && by_id.count(id)) edges[n.id].push_back(id);
      std::string t = resolve(ref, ptr, n.id);
      if (!t.empty() && t != c.inputs[std::size_t(i)].type)
        err(ptr, n.id,
            "type mismatch: input `" + port + "` of " + c.name + " takes `" + c.inputs[std::size_t(i)].type +
                "`, but `" + ref + "` is `" + t + "`");
    }
    for (const auto& in : c.inputs)
      if (!in.optional && !connected.count(in.name))
        err(n.pointer + "/in", n.id,
            "required input `" + in.name + "` (" + in.type + ") of " + c.name + " is not connected");
  }

  // Exposed params (a subgraph file): each names an existing node's param.
  for (const auto& [name, target] : spec.params) {
    const std::string ptr = "/params/" + escape_pointer(name);
    auto [id, param] = split_ref(target);
    auto it = by_id.find(id);
    if (param.empty() || it == by_id.end()) {
      err(ptr, "",
          "exposed param `" + name + "` must name a node's param as \"node.param\", got `" + target + "`; " +
              suggest(id, ids, "nodes"));
      continue;
    }
    const Contract* c = contract_of(*it->second);
    if (c && !c->param(param))
      err(ptr, id,
          "exposed param `" + name + "` names `" + target + "`, but " + c->name + " has no param `" + param +
              "`; " + suggest(param, c->param_names(), "params of " + c->name));
  }

  // Outputs.
  for (const auto& [name, ref] : spec.outputs) {
    const std::string ptr = "/outputs/" + escape_pointer(name);
    auto [id, port] = split_ref(ref);
    if (port.empty() && !inputs.count(id)) {
      err(ptr, "",
          "graph output `" + name + "` must name a node port as \"node.port\", got `" + ref + "`" +
              (by_id.count(id) ? "; ports of " + id + ": " +
                                     [&, node = id] {  // clang < 16 cannot capture a binding
                                       const Contract* e = contract_of(*by_id[node]);
                                       std::string s;
                                       if (e)
                                         for (const auto& o : e->outputs)
                                           s += (s.empty() ? "" : ", ") + o.name;
                                       return s;
                                     }()
                               : std::string()));
      continue;
    }
    resolve(ref, ptr, "");
  }

  // Cycles: depth-first search over upstream edges, naming the nodes on the first cycle found per component.
  std::map<std::string, int> state;  // 0 new, 1 on stack, 2 done
  std::vector<std::string> stack;
  std::set<std::string> reported;
  std::function<void(const std::string&)> dfs = [&](const std::string& v) {
    state[v] = 1;
    stack.push_back(v);
    for (const auto& u : edges[v]) {
      if (state[u] == 1) {
        auto it = std::find(stack.begin(), stack.end(), u);
        std::vector<std::string> cyc(it, stack.end());
        std::string key;
        auto sorted = cyc;
        std::sort(sorted.begin(), sorted.end());
        for (const auto& x : sorted) key += x + ",";
        if (reported.insert(key).second) {
          // Report in data-flow order (upstream first), starting at the node that comes first in the file.
          std::reverse(cyc.begin(), cyc.end());
          auto first =
              std::min_element(cyc.begin(), cyc.end(), [&](const std::string& a, const std::string& b) {
                return std::find(ids.begin(), ids.end(), a) < std::find(ids.begin(), ids.end(), b);
              });
          std::rotate(cyc.begin(), first, cyc.end());
          std::string path;
          for (const auto& x : cyc) path += x + " -> ";
          path += cyc.front();
          err(by_id[cyc.front()]->pointer, cyc.front(), "cycle: " + path + "; a graph must be acyclic");
        }
      } else if (state[u] == 0) {
        dfs(u);
      }
    }
    stack.pop_back();
    state[v] = 2;
  };
  for (const auto& id : ids)
    if (state[id] == 0) dfs(id);
}

GraphSpec flatten(const GraphSpec& spec) {
  GraphSpec out = spec;
  out.nodes.clear();
  std::map<std::string, std::string> alias;  // "sub.output" -> the reference it stands for
  for (const auto& n : spec.nodes) {
    if (!n.sub || !n.map.empty()) {  // a stage node, or a map node (its body is compiled on its own)
      out.nodes.push_back(n);
      continue;
    }
    GraphSpec child = *n.sub;
    for (const auto& [name, target] : child.params) {  // the outer node's values of exposed params
      if (!n.params.contains(name)) continue;
      auto [id, param] = split_ref(target);
      NodeSpec* inner = child.node(id);
      inner->params[param] = n.params[name];
      if (auto o = n.param_origin.find(name); o != n.param_origin.end())
        inner->param_origin[param] = o->second;
    }
    GraphSpec flat = flatten(child);
    std::set<std::string> feeding;  // the child's nodes that something in the child reads
    for (const auto& m : flat.nodes)
      for (const auto* refs : {&m.in, &m.map})
        for (const auto& [port, ref] : *refs) feeding.insert(split_ref(ref).first);
    for (const auto& [name, ref] : flat.outputs) feeding.insert(split_ref(ref).first);
    std::map<std::string, std::string> bound(n.in.begin(), n.in.end());  // child input -> outer reference
    auto rewrite = [&](const std::string& ref) {
      auto [id, port] = split_ref(ref);
      return port.empty() ? bound[id] : n.id + "/" + ref;
    };
    for (auto m : flat.nodes) {
      m.feeds_in_its_file = feeding.count(m.id) > 0;
      m.id = n.id + "/" + m.id;
      if (m.file.empty()) m.file = flat.file;
      m.pointer = n.pointer + "/graph -> " + flat.file + ":" + m.pointer;
      for (auto& [port, ref] : m.in) ref = rewrite(ref);
      for (auto& [port, ref] : m.map) ref = rewrite(ref);
      out.nodes.push_back(std::move(m));
    }
    for (const auto& [name, ref] : flat.outputs) alias[n.id + "." + name] = rewrite(ref);
  }
  auto resolve = [&](std::string& ref) {
    for (auto it = alias.find(ref); it != alias.end(); it = alias.find(ref)) ref = it->second;
  };
  for (auto& n : out.nodes) {
    for (auto& [port, ref] : n.in) resolve(ref);
    for (auto& [port, ref] : n.map) resolve(ref);
  }
  for (auto& [name, ref] : out.outputs) resolve(ref);
  // What runs: the graph's own nodes, inner sinks, the nodes the outputs read, and what they read.
  std::map<std::string, const NodeSpec*> by_id;
  for (const auto& m : out.nodes) by_id[m.id] = &m;
  std::set<std::string> live;
  std::vector<std::string> todo;
  auto need = [&](const std::string& id) {
    if (by_id.count(id) && live.insert(id).second) todo.push_back(id);
  };
  for (const auto& m : out.nodes)
    if (!m.feeds_in_its_file) need(m.id);
  for (const auto& [name, ref] : out.outputs) need(split_ref(ref).first);
  while (!todo.empty()) {
    const NodeSpec* m = by_id.at(todo.back());
    todo.pop_back();
    for (const auto* refs : {&m->in, &m->map})
      for (const auto& [port, ref] : *refs) need(split_ref(ref).first);
  }
  std::erase_if(out.nodes, [&](const NodeSpec& m) { return !live.count(m.id); });
  return out;
}

}  // namespace gf
