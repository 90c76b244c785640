#include "graspflow/core/executor.hpp"

#include <tbb/concurrent_queue.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "graspflow/core/graph_paths.hpp"
#include "graspflow/core/list.hpp"
#include "graspflow/core/plugin.hpp"
#include "graspflow/core/type_registry.hpp"

// ThreadSanitizer cannot see oneTBB's synchronization when libtbb is not built with TSan (Debian's is not).
// These annotations state, to TSan, exactly the ordering parallel_pipeline documents and nothing more: a
// frame (token) passes from one filter to the next (release at the end of a filter, acquire at the start of
// the next, keyed by the frame); a serial filter runs one frame after the other (keyed by the filter); what
// the caller wrote before the pipeline is seen by every filter, and what the filters wrote is seen by the
// caller after it returns. Races between two frames in parallel filters stay visible. No-ops otherwise.
// Each filter acquires before it reads anything its closure holds (reading a capture is itself a read of
// what the caller wrote): the source filter on a key at a fixed address (so that two streams started at
// once order their callers before both sources: the one ordering this adds that TBB does not promise),
// the other filters on their frame, which is their argument.
#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#define GF_TSAN_ACQUIRE(p) __tsan_acquire((void*)(p))
#define GF_TSAN_RELEASE(p) __tsan_release((void*)(p))
namespace {
struct TsanReleaseOnExit {  // also when a stage throws out of a filter
  explicit TsanReleaseOnExit(void* k) : key(k) {}
  ~TsanReleaseOnExit() { __tsan_release(key); }
  void* key;
};
}  // namespace
#define GF_TSAN_RELEASE_ON_EXIT(p) TsanReleaseOnExit gf_tsan_guard_((void*)(p))
#else
#define GF_TSAN_RELEASE_ON_EXIT(p) ((void)0)
#define GF_TSAN_ACQUIRE(p) ((void)0)
#define GF_TSAN_RELEASE(p) ((void)0)
#endif

namespace {
[[maybe_unused]] char g_tsan_pipeline_start = 0;  // the source filter's key (see the top)
}  // namespace

namespace gf {

const Packet& Context::in(std::size_t i) const {
  if (!has(i)) throw std::out_of_range("input " + std::to_string(i) + " is not connected or empty");
  return *in_[i];
}

void Context::emit(std::size_t i, Packet p) {
  if (i >= n_out_)
    throw std::out_of_range("output index " + std::to_string(i) + " beyond the contract's outputs");
  out_[i] = std::move(p);
}

const Packet& Frame::output(const std::string& name) const {
  if (names)
    for (std::size_t i = 0; i < names->size(); ++i)
      if ((*names)[i] == name) return outputs[i];
  std::string all;
  if (names)
    for (const auto& n : *names) all += (all.empty() ? "" : ", ") + n;
  throw std::out_of_range("graph has no output `" + name + "`; outputs: " + all);
}

bool Frame::has(const std::string& name) const {
  if (names)
    for (std::size_t i = 0; i < names->size(); ++i)
      if ((*names)[i] == name) return !outputs[i].empty();
  return false;
}

namespace {

struct MapBody;

struct NodeRt {
  std::string id;
  std::shared_ptr<const Contract> contract;  // the stage's, or a map node's (graph.hpp node_contract)
  std::unique_ptr<Stage> stage;
  std::shared_ptr<MapBody> map;  // a map node: its body
  std::vector<int> in_slot;      // -1: unconnected optional input
  std::vector<bool> in_optional;
  int out_base = 0;
  int n_out = 0;
  bool stateful = false, source = false, mixed = false;
};

struct FrameState {
  std::vector<Packet> slots;
  std::vector<const Packet*> scratch;
  int64_t ts = 0;
  uint64_t index = 0;
  bool dropped = false;
  std::string dropped_by, reason;
};

std::string stamp(int64_t ns) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(6);
  o << double(ns) * 1e-9;
  return o.str();
}

}  // namespace

struct Graph::Impl {
  GraphSpec spec;
  std::vector<NodeRt> nodes;  // topological order
  int n_slots = 0;
  std::vector<std::string> input_names, output_names;
  std::vector<int> input_slots, output_slots;
  int source = -1;
  std::size_t max_inputs = 0;
  Profiler profiler;
  int threads = 1;                         // > 1: map nodes run their elements in parallel
  bool element_mode = false;               // a map body: a failing node fails only what depends on it
  std::unique_ptr<tbb::task_arena> arena;  // embedded runs with threads (set_threads)

  void run_map(std::size_t k, Context& ctx);

  FrameState new_frame() const {
    FrameState f;
    f.slots.resize(std::size_t(n_slots));
    f.scratch.resize(max_inputs);
    return f;
  }

  // Runs node k on frame f; returns false when the frame must stop (dropped under skip_frame).
  bool run_node(std::size_t k, FrameState& f, bool finishing = false) {
    NodeRt& n = nodes[k];
    if (f.dropped) return false;
    const Packet* first = nullptr;
    for (std::size_t i = 0; i < n.in_slot.size(); ++i) {
      const Packet* p = n.in_slot[i] >= 0 ? &f.slots[std::size_t(n.in_slot[i])] : nullptr;
      if (p && p->empty()) p = nullptr;
      if (!p && !n.in_optional[i] && !finishing) return true;  // upstream emitted nothing: node does not run
      f.scratch[i] = p;
      if (p && !first) first = p;
    }
    int64_t ts = first ? first->timestamp_ns() : f.ts;
    Context ctx(f.scratch.data(), f.slots.data() + n.out_base, n.in_slot.size(), std::size_t(n.n_out), ts);
    auto start = Profiler::Clock::now();
    try {
      if (!n.mixed && !finishing)
        for (std::size_t i = 0; i < n.in_slot.size(); ++i)
          if (f.scratch[i] && f.scratch[i]->timestamp_ns() != ts)
            throw std::runtime_error("inputs carry different timestamps (`" + n.contract->inputs[0].name +
                                     "` at " + stamp(ts) + " s, `" + n.contract->inputs[i].name + "` at " +
                                     stamp(f.scratch[i]->timestamp_ns()) +
                                     " s); streams with different clocks need a `sync` node first");
      if (n.map)
        run_map(k, ctx);
      else if (finishing)
        n.stage->finish(ctx);
      else
        n.stage->process(ctx);
    } catch (const std::exception& e) {
      profiler.record(k, start, Profiler::Clock::now(), ts);
      StageError se(n.id, n.contract->name, ts, e.what());
      if (element_mode) {  // a map body: this node's outputs stay empty, independent nodes still run
        profiler.count_drop(k, "error");
        if (f.reason.empty()) f.reason = se.what();
        return true;
      }
      if (spec.on_error == ErrorPolicy::Stop) throw se;
      profiler.count_drop(k, "error");
      f.dropped = true;
      f.dropped_by = n.id;
      f.reason = std::string("error: ") + se.what();
      for (int o = 0; o < n.n_out; ++o) f.slots[std::size_t(n.out_base + o)] = Packet();
      return false;
    }
    profiler.record(k, start, Profiler::Clock::now(), ts);
    if (!ctx.drop_reason().empty()) {
      profiler.count_drop(k, ctx.drop_reason(), ctx.drop_count());
      if (f.dropped_by.empty()) f.dropped_by = n.id, f.reason = ctx.drop_reason();
    }
    return true;
  }

  void run_range(std::size_t from, std::size_t to, FrameState& f) {
    for (std::size_t k = from; k < to; ++k)
      if (!nodes[k].source && !run_node(k, f)) return;
  }

  Frame to_frame(FrameState& f) const {
    Frame out;
    out.timestamp_ns = f.ts;
    out.index = f.index;
    out.names = &output_names;
    out.outputs.reserve(output_slots.size());
    for (int s : output_slots) out.outputs.push_back(f.dropped ? Packet() : f.slots[std::size_t(s)]);
    // A frame is stamped like its outputs: a buffering stage (sync) may emit an earlier frame's packets.
    for (const auto& p : out.outputs)
      if (!p.empty()) {
        out.timestamp_ns = p.timestamp_ns();
        break;
      }
    out.dropped_by = f.dropped ? f.dropped_by : "";
    out.drop_reason = f.dropped ? f.reason : "";
    return out;
  }

  static bool any_output(const Frame& fr) {
    return std::any_of(fr.outputs.begin(), fr.outputs.end(), [](const Packet& p) { return !p.empty(); });
  }

  // After the source ends: let buffering nodes flush; whatever they emit flows downstream.
  void finish(const std::function<void(const Frame&)>& deliver, RunSummary& sum, uint64_t& index) {
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      if (!nodes[k].stateful || nodes[k].source) continue;
      for (int guard = 0; guard < 1'000'000; ++guard) {
        FrameState f = new_frame();
        f.index = index;
        if (!run_node(k, f, /*finishing=*/true)) break;
        bool emitted = false;
        for (int o = 0; o < nodes[k].n_out; ++o)
          if (!f.slots[std::size_t(nodes[k].out_base + o)].empty()) emitted = true;
        if (!emitted) break;
        for (int o = 0; o < nodes[k].n_out; ++o)
          if (!f.slots[std::size_t(nodes[k].out_base + o)].empty()) {
            f.ts = f.slots[std::size_t(nodes[k].out_base + o)].timestamp_ns();
            break;
          }
        run_range(k + 1, nodes.size(), f);
        Frame fr = to_frame(f);
        if (any_output(fr)) {
          ++sum.delivered;
          ++index;
          deliver(fr);
        }
      }
    }
  }
};

Graph::Graph(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Graph::Graph(Graph&&) noexcept = default;
Graph& Graph::operator=(Graph&&) noexcept = default;
Graph::~Graph() = default;

const GraphSpec& Graph::spec() const {
  return impl_->spec;
}
const std::vector<std::string>& Graph::input_names() const {
  return impl_->input_names;
}
const std::vector<std::string>& Graph::output_names() const {
  return impl_->output_names;
}
bool Graph::has_source() const {
  return impl_->source >= 0;
}
Profiler& Graph::profiler() {
  return impl_->profiler;
}
const Profiler& Graph::profiler() const {
  return impl_->profiler;
}

namespace {

// A map node's body: one stage, or a compiled subgraph, run once per element.
struct MapBody {
  std::shared_ptr<const Contract> body;  // the body's contract (inputs in the node's input order)
  std::unique_ptr<Stage> stage;          // a stage body
  std::unique_ptr<Graph::Impl> plan;     // a subgraph body: its inputs and outputs in contract order
  std::size_t element = 0;               // the mapped input
  const PortTypeInfo* seq = nullptr;     // the type of the list source (splits it)
  std::vector<std::string> element_types;
};

// The outer node's values of a subgraph's exposed params, written into the subgraph's nodes.
void apply_exposed(GraphSpec& child, const NodeSpec& outer) {
  for (const auto& [name, target] : child.params) {
    if (!outer.params.contains(name)) continue;
    auto [id, param] = split_ref(target);
    if (NodeSpec* inner = child.node(id)) inner->params[param] = outer.params[name];
  }
}

std::unique_ptr<Graph::Impl> build(const GraphSpec& spec, const Registry& registry);

}  // namespace

void Graph::Impl::run_map(std::size_t k, Context& ctx) {
  MapBody& m = *nodes[k].map;
  const Packet& whole = ctx.in(m.element);
  const std::vector<std::string>* upstream = nullptr;  // why elements of a list source failed
  std::vector<Packet> elems;
  if (whole.holds<PacketList>()) {
    elems = whole.get<PacketList>().items;
    upstream = &whole.get<PacketList>().errors;
  } else {
    elems = m.seq->split(whole);
  }
  const std::size_t n = elems.size(), n_in = m.body->inputs.size(), n_out = m.body->outputs.size();
  std::vector<PacketList> outs(n_out);
  for (std::size_t o = 0; o < n_out; ++o) {
    outs[o].element_type = m.element_types[o];
    outs[o].items.resize(n);
    outs[o].errors.resize(n);
  }
  auto fail = [&](std::size_t e, const std::string& why) {
    for (auto& l : outs) l.errors[e] = why;
  };
  const int64_t ts = ctx.timestamp_ns();
  auto one = [&](std::size_t e) {
    if (elems[e].empty()) {
      fail(e, "element " + std::to_string(e) + " failed upstream: " +
                  (upstream && !(*upstream)[e].empty() ? (*upstream)[e] : std::string("empty")));
      return;
    }
    if (m.stage) {
      constexpr std::size_t kSmall = 16;
      const Packet* in_small[kSmall];
      Packet out_small[kSmall];
      std::vector<const Packet*> in_big;
      std::vector<Packet> out_big;
      const Packet** in = in_small;
      Packet* out = out_small;
      if (n_in > kSmall) in_big.resize(n_in), in = in_big.data();
      if (n_out > kSmall) out_big.resize(n_out), out = out_big.data();
      for (std::size_t i = 0; i < n_in; ++i)
        in[i] = i == m.element ? &elems[e] : (ctx.has(i) ? &ctx.in(i) : nullptr);
      Context c(in, out, n_in, n_out, ts);
      try {
        m.stage->process(c);
      } catch (const std::exception& ex) {
        fail(e, "element " + std::to_string(e) + ": " + m.body->name + " failed: " + ex.what());
        return;
      }
      for (std::size_t o = 0; o < n_out; ++o) {
        if (out[o].empty())
          outs[o].errors[e] = "element " + std::to_string(e) + ": " + m.body->name + " emitted no `" +
                              m.body->outputs[o].name + "`" +
                              (c.drop_reason().empty() ? "" : " (" + c.drop_reason() + ")");
        else
          outs[o].items[e] = std::move(out[o]);
      }
      return;
    }
    Impl& plan = *m.plan;
    FrameState f = plan.new_frame();
    f.ts = ts;
    for (std::size_t i = 0; i < n_in; ++i)
      f.slots[std::size_t(plan.input_slots[i])] =
          i == m.element ? elems[e] : (ctx.has(i) ? ctx.in(i) : Packet());
    try {
      plan.run_range(0, plan.nodes.size(), f);
    } catch (const std::exception& ex) {
      fail(e, "element " + std::to_string(e) + ": " + ex.what());
      return;
    }
    for (std::size_t o = 0; o < n_out; ++o) {
      Packet& p = f.slots[std::size_t(plan.output_slots[o])];
      if (p.empty())
        outs[o].errors[e] =
            "element " + std::to_string(e) + ": " +
            (f.reason.empty() ? m.body->name + " emitted no `" + m.body->outputs[o].name + "`" : f.reason);
      else
        outs[o].items[e] = std::move(p);
    }
  };
  if (threads > 1 && n > 1)
    tbb::parallel_for(std::size_t(0), n, one);
  else
    for (std::size_t e = 0; e < n; ++e) one(e);
  profiler.count_elements(k, n);
  for (std::size_t o = 0; o < n_out; ++o) ctx.output(o, std::move(outs[o]));
}

namespace {

std::unique_ptr<Graph::Impl> build(const GraphSpec& spec, const Registry& registry) {
  auto impl = std::make_unique<Graph::Impl>();
  impl->spec = spec;
  std::map<std::string, int> slot_of;  // "input" or "node.port" -> slot
  std::map<int, std::string> type_of;  // slot -> port type
  for (const auto& [name, type] : spec.inputs) {
    slot_of[name] = impl->n_slots;
    type_of[impl->n_slots] = type;
    impl->input_names.push_back(name);
    impl->input_slots.push_back(impl->n_slots++);
  }
  // Topological order (Kahn), stable in file order.
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < spec.nodes.size(); ++i) index[spec.nodes[i].id] = i;
  std::vector<std::vector<std::size_t>> down(spec.nodes.size());
  std::vector<int> indeg(spec.nodes.size(), 0);
  for (std::size_t i = 0; i < spec.nodes.size(); ++i) {
    auto edge = [&](const std::string& ref) {
      auto [id, p] = split_ref(ref);
      if (!p.empty()) down[index[id]].push_back(i), ++indeg[i];
    };
    for (const auto& [port, ref] : spec.nodes[i].in) edge(ref);
    for (const auto& [port, ref] : spec.nodes[i].map) edge(ref);
  }
  std::set<std::size_t> ready;
  for (std::size_t i = 0; i < spec.nodes.size(); ++i)
    if (indeg[i] == 0) ready.insert(i);
  std::vector<std::size_t> order;
  while (!ready.empty()) {
    std::size_t i = *ready.begin();
    ready.erase(ready.begin());
    order.push_back(i);
    for (auto d : down[i])
      if (--indeg[d] == 0) ready.insert(d);
  }
  for (std::size_t i : order) {
    const NodeSpec& ns = spec.nodes[i];
    const std::string& file = ns.file.empty() ? spec.file : ns.file;
    NodeRt n;
    n.id = ns.id;
    n.contract = node_contract(ns, registry);
    const Contract& c = *n.contract;
    n.stateful = c.stateful;
    n.source = c.source;
    n.mixed = c.mixed_timestamps;
    n.out_base = impl->n_slots;
    n.n_out = int(c.outputs.size());
    for (const auto& o : c.outputs) {
      type_of[impl->n_slots] = o.type;
      slot_of[ns.id + "." + o.name] = impl->n_slots++;
    }
    for (const auto& in : c.inputs) {
      int s = -1;
      for (const auto& [port, ref] : ns.in)
        if (port == in.name) s = slot_of.at(ref);
      for (const auto& [port, ref] : ns.map)
        if (port == in.name) s = slot_of.at(ref);
      n.in_slot.push_back(s);
      n.in_optional.push_back(in.optional);
    }
    impl->max_inputs = std::max(impl->max_inputs, n.in_slot.size());
    try {
      if (!ns.map.empty()) {
        auto m = std::make_shared<MapBody>();
        m->element = std::size_t(c.input_index(ns.map.front().first));
        m->seq = TypeRegistry::instance().find(type_of.at(n.in_slot[m->element]));
        for (const auto& o : c.outputs) m->element_types.push_back(list_element(o.type));
        if (ns.sub) {
          GraphSpec body = *ns.sub;
          apply_exposed(body, ns);
          body.on_error = ErrorPolicy::Stop;  // an element's failure is caught by the map, not the frame's
          m->body = graph_contract(body, registry);
          GraphSpec flat = flatten(body);
          for (auto& b : flat.nodes) {  // inner nodes are named under the map node, as in flattening
            b.id = ns.id + "/" + b.id;
            if (b.file.empty()) b.file = flat.file;
            for (auto* refs : {&b.in, &b.map})
              for (auto& [port, ref] : *refs)
                if (!split_ref(ref).second.empty()) ref = ns.id + "/" + ref;
          }
          for (auto& [name, ref] : flat.outputs)
            if (!split_ref(ref).second.empty()) ref = ns.id + "/" + ref;
          m->plan = build(flat, registry);
          m->plan->element_mode = true;
        } else {
          const StageEntry* e = registry.find(ns.stage);
          m->body = std::shared_ptr<const Contract>(std::shared_ptr<const Contract>(), &e->contract);
          m->stage = e->factory(Params(e->contract, ns.params));
        }
        n.map = std::move(m);
      } else {
        const StageEntry* e = registry.find(ns.stage);
        n.stage = e->factory(Params(e->contract, ns.params));
      }
    } catch (const ValidationError&) {
      throw;
    } catch (const std::exception& ex) {
      throw ValidationError(
          {{file, ns.pointer, ns.id, "stage " + c.name + " could not start: " + ex.what()}});
    }
    if (n.source) {
      if (impl->source >= 0)
        throw ValidationError({{file, ns.pointer, ns.id,
                                "a graph may hold one source node; `" +
                                    impl->nodes[std::size_t(impl->source)].id + "` is one already"}});
      impl->source = int(impl->nodes.size());
    }
    impl->nodes.push_back(std::move(n));
  }
  for (const auto& [name, ref] : spec.outputs) {
    impl->output_names.push_back(name);
    impl->output_slots.push_back(slot_of.at(ref));
  }
  std::vector<std::pair<std::string, std::string>> ids;
  for (const auto& n : impl->nodes) ids.emplace_back(n.id, n.contract->name);
  impl->profiler.reset(ids);
  return impl;
}

}  // namespace

Graph Graph::compile(const GraphSpec& spec, const Registry& registry) {
  std::vector<Diagnostic> diags;
  validate(spec, registry, diags);
  if (!diags.empty()) throw ValidationError(std::move(diags));
  return Graph(build(flatten(spec), registry));
}

void Graph::set_threads(int threads) {
  impl_->threads = std::clamp(threads, 1, std::max(1, tbb::info::default_concurrency()));
  impl_->arena = impl_->threads > 1 ? std::make_unique<tbb::task_arena>(impl_->threads) : nullptr;
}

Graph Graph::load(const std::string& path, PluginLoader& loader, const std::vector<std::string>& sets) {
  std::vector<Diagnostic> diags;
  GraphSpec spec = read_graph_file(path, diags);
  for (const auto& s : sets) apply_override(spec, s, diags);
  load_plugins(spec, loader, diags);
  if (diags.empty() || !spec.nodes.empty()) {
    std::vector<Diagnostic> more;
    validate(spec, loader.registry(), more);
    resolve_read_paths(spec, loader.registry(), more);
    diags.insert(diags.end(), more.begin(), more.end());
  }
  if (!diags.empty()) throw ValidationError(std::move(diags));
  return compile(spec, loader.registry());
}

Frame Graph::run(const std::map<std::string, Packet>& inputs, int64_t ts) {
  std::vector<Packet> v(impl_->input_names.size());
  for (const auto& [name, p] : inputs) {
    auto it = std::find(impl_->input_names.begin(), impl_->input_names.end(), name);
    if (it == impl_->input_names.end()) {
      std::string all;
      for (const auto& n : impl_->input_names) all += (all.empty() ? "" : ", ") + n;
      throw std::invalid_argument("graph `" + impl_->spec.name + "` has no input `" + name +
                                  "`; inputs: " + all);
    }
    v[std::size_t(it - impl_->input_names.begin())] = p;
  }
  return run(v, ts);
}

Frame Graph::run(const std::vector<Packet>& inputs, int64_t ts) {
  FrameState f = impl_->new_frame();
  f.ts = ts;
  for (std::size_t i = 0; i < inputs.size() && i < impl_->input_slots.size(); ++i)
    f.slots[std::size_t(impl_->input_slots[i])] = inputs[i].empty() ? inputs[i] : inputs[i].at(ts);
  if (impl_->arena)
    impl_->arena->execute([&] { impl_->run_range(0, impl_->nodes.size(), f); });
  else
    impl_->run_range(0, impl_->nodes.size(), f);
  return impl_->to_frame(f);
}

RunSummary Graph::stream(const StreamOptions& options, const std::function<void(const Frame&)>& deliver) {
  Impl& g = *impl_;
  if (g.source < 0)
    throw std::invalid_argument("graph `" + g.spec.name +
                                "` has no source node; give it one or run it embedded");
  RunSummary sum;
  auto t0 = std::chrono::steady_clock::now();
  // More threads than cores only adds contention (and oneTBB refuses the extra workers anyway).
  const int threads = std::clamp(options.threads, 1, std::max(1, tbb::info::default_concurrency()));
  struct ThreadsFor {  // map nodes see the stream's threads for its duration
    Impl& g;
    int saved;
    ~ThreadsFor() { g.threads = saved; }
  } threads_for{g, g.threads};
  g.threads = threads;
  int tokens = options.max_in_flight > 0 ? options.max_in_flight
                                         : (g.spec.max_in_flight > 0 ? g.spec.max_in_flight : 2 * threads);
  NodeRt& source = g.nodes[std::size_t(g.source)];
  int64_t total = -1;
  if (auto* s = dynamic_cast<SourceStage*>(source.stage.get())) total = s->frame_count();

  // `produced` is written by the source filter and read by the delivery filter (progress), which oneTBB may
  // run at the same time on two threads: atomic (TSan found the race).
  std::atomic<uint64_t> produced{0};
  uint64_t delivered_index = 0;
  std::atomic<uint64_t> in_flight{0};
  uint64_t max_seen = 0;

  // Frame states are recycled through a pool that owns them (nothing leaks when a stage throws).
  std::vector<std::unique_ptr<FrameState>> pool;
  tbb::concurrent_queue<FrameState*> free_frames;
  std::mutex pool_mu;
  auto acquire = [&]() -> FrameState* {
    FrameState* f = nullptr;
    if (free_frames.try_pop(f)) {
      GF_TSAN_ACQUIRE(f);
      for (auto& s : f->slots) s = Packet();
      f->dropped = false, f->dropped_by.clear(), f->reason.clear();
      return f;
    }
    std::lock_guard<std::mutex> lock(pool_mu);
    pool.push_back(std::make_unique<FrameState>(g.new_frame()));
    return pool.back().get();
  };

  // Produce one frame from the source; nullptr at the end of the stream.
  auto produce = [&]() -> FrameState* {
    if (options.cancel && options.cancel->load()) {
      sum.cancelled = true;
      return nullptr;
    }
    FrameState* f = acquire();
    f->index = produced.load(std::memory_order_relaxed);
    Context ctx(nullptr, f->slots.data() + source.out_base, 0, std::size_t(source.n_out), 0);
    auto start = Profiler::Clock::now();
    bool more;
    try {
      more = source.stage->produce(ctx);
    } catch (const std::exception& e) {
      throw StageError(source.id, source.contract->name, ctx.timestamp_ns(), e.what());
    }
    if (!more) {
      GF_TSAN_RELEASE(f);
      free_frames.push(f);
      return nullptr;
    }
    g.profiler.record(std::size_t(g.source), start, Profiler::Clock::now(), ctx.timestamp_ns());
    if (!ctx.drop_reason().empty()) {
      g.profiler.count_drop(std::size_t(g.source), ctx.drop_reason(), ctx.drop_count());
      f->dropped_by = source.id, f->reason = ctx.drop_reason();
    }
    f->ts = ctx.timestamp_ns();
    produced.fetch_add(1, std::memory_order_relaxed);
    uint64_t now = ++in_flight;
    if (now > max_seen) max_seen = now;  // only the serial source filter writes max_seen
    return f;
  };
  auto finish_frame = [&](FrameState* f) {
    Frame fr = g.to_frame(*f);
    for (auto& s : f->slots) s = Packet();
    GF_TSAN_RELEASE(f);
    free_frames.push(f);
    --in_flight;
    if (Impl::any_output(fr)) {
      fr.index = delivered_index++;
      ++sum.delivered;
      deliver(fr);
    }
    if (options.progress) options.progress(produced.load(std::memory_order_relaxed), total);
  };

  if (threads == 1) {
    while (FrameState* f = produce()) {
      g.run_range(0, g.nodes.size(), *f);
      finish_frame(f);
    }
  } else {
    // Consecutive nodes of the same kind form one pipeline filter: serial for stateful, parallel otherwise.
    struct Segment {
      std::size_t from, to;
      bool serial;
    };
    std::vector<Segment> segs;
    for (std::size_t k = 0; k < g.nodes.size(); ++k) {
      if (g.nodes[k].source) continue;
      bool serial = g.nodes[k].stateful;
      if (!segs.empty() && segs.back().serial == serial && segs.back().to == k)
        segs.back().to = k + 1;
      else
        segs.push_back({k, k + 1, serial});
    }
    tbb::task_arena arena(threads);
    char after = 0, source_order = 0, delivery_order = 0;  // TSan keys (see the top)
    struct AcquireAfter {  // on return and when a stage error leaves the pipeline
      char* key;
      ~AcquireAfter() { GF_TSAN_ACQUIRE(key); }
    } acquire_after{&after};
    arena.execute([&] {
      tbb::filter<void, FrameState*> chain = tbb::make_filter<void, FrameState*>(
          tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) -> FrameState* {
            GF_TSAN_ACQUIRE(&g_tsan_pipeline_start);
            GF_TSAN_RELEASE_ON_EXIT(&after);
            GF_TSAN_ACQUIRE(&source_order);
            FrameState* f = produce();
            if (!f) fc.stop();
            if (f) GF_TSAN_RELEASE(f);
            GF_TSAN_RELEASE(&source_order);
            return f;
          });
      std::vector<std::unique_ptr<char>> order(segs.size());  // one key per serial filter
      for (std::size_t k = 0; k < segs.size(); ++k) {
        const Segment s = segs[k];
        order[k] = std::make_unique<char>(0);
        char* key = s.serial ? order[k].get() : nullptr;
        chain = chain & tbb::make_filter<FrameState*, FrameState*>(
                            s.serial ? tbb::filter_mode::serial_in_order : tbb::filter_mode::parallel,
                            [&g, &after, s, key](FrameState* f) {
                              GF_TSAN_ACQUIRE(f);
                              GF_TSAN_RELEASE_ON_EXIT(&after);
                              if (key) GF_TSAN_ACQUIRE(key);
                              g.run_range(s.from, s.to, *f);
                              if (key) GF_TSAN_RELEASE(key);
                              GF_TSAN_RELEASE(f);
                              return f;
                            });
      }
      const tbb::filter<void, void> all =
          chain & tbb::make_filter<FrameState*, void>(tbb::filter_mode::serial_in_order, [&](FrameState* f) {
            GF_TSAN_ACQUIRE(f);
            GF_TSAN_RELEASE_ON_EXIT(&after);
            GF_TSAN_ACQUIRE(&delivery_order);
            finish_frame(f);
            GF_TSAN_RELEASE(&delivery_order);
          });
      GF_TSAN_RELEASE(&g_tsan_pipeline_start);  // every filter (its closure) is built
      tbb::parallel_pipeline(std::size_t(tokens), all);
    });
    (void)source_order, (void)delivery_order, (void)acquire_after;
  }
  g.finish(deliver, sum, delivered_index);
  sum.frames = produced.load();
  sum.max_in_flight_seen = max_seen;
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace gf
