// libgraspflow_testing.so: small integer stages for the runtime's own tests (not installed).
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "fault_rule.hpp"
#include "graspflow/core/graspflow.hpp"
#include "graspflow/core/list.hpp"

namespace {

using gf::Context;
using gf::Contract;
using gf::Params;

void busy_wait_us(long long us) {
  if (us <= 0) return;
  auto end = std::chrono::steady_clock::now() + std::chrono::microseconds(us);
  while (std::chrono::steady_clock::now() < end) {
  }
}

// Emits 0, 1, 2, ... count-1 as `int`, stamped start_ns + i * period_ns.
class CounterSource final : public gf::SourceStage {
 public:
  static Contract contract() {
    Contract c{"counter_source", "Emits the integers 0 .. count-1, one per frame"};
    c.output("value", "int", "frame index");
    c.param_int("count", 100, 0, 100'000'000, "frames", "number of frames");
    c.param_int("period_ns", 33'333'333, 1, 1'000'000'000'000, "ns", "time between frames");
    c.param_int("path_is_ignored", 0, 0, 1, "", "unused");
    c.mark_source();
    return c;
  }
  explicit CounterSource(const Params& p) : count_(p.get_int("count")), period_(p.get_int("period_ns")) {}
  bool produce(Context& ctx) override {
    if (i_ >= count_) return false;
    ctx.set_timestamp_ns(1'000'000'000 + i_ * period_);
    ctx.output<int64_t>(0, i_++);
    return true;
  }
  int64_t frame_count() const override { return count_; }

 private:
  int64_t count_, period_, i_ = 0;
};

// a + k, optionally spinning `delay_us` to make parallelism observable.
class Add final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"add", "Adds a constant"};
    c.input("a", "int", "operand");
    c.output("sum", "int", "a + k");
    c.param_int("k", 1, -1'000'000, 1'000'000, "", "constant added");
    c.param_int("delay_us", 0, 0, 1'000'000, "us", "busy-wait per call");
    return c;
  }
  explicit Add(const Params& p) : k_(p.get_int("k")), delay_(p.get_int("delay_us")) {}
  void process(Context& ctx) override {
    busy_wait_us(delay_);
    ctx.output<int64_t>(0, ctx.input<int64_t>(0) + k_);
  }

 private:
  int64_t k_, delay_;
};

class Add2 final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"add2", "Adds two integers; `b` is optional (0 when absent)"};
    c.input("a", "int", "first operand");
    c.input("b", "int", "second operand", /*optional=*/true);
    c.output("sum", "int", "a + b");
    return c;
  }
  explicit Add2(const Params&) {}
  void process(Context& ctx) override {
    ctx.output<int64_t>(0, ctx.input<int64_t>(0) + (ctx.has(1) ? ctx.input<int64_t>(1) : 0));
  }
};

class ToDouble final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"to_double", "Converts int to double"};
    c.input("a", "int", "value");
    c.output("x", "double", "value as double");
    c.param_double("scale", 1.0, -1e9, 1e9, "", "factor");
    c.param_choice("mode", "plain", {"plain", "negate"}, "how to convert");
    c.param_int_range("window", 0, 10, 0, 100, "px", "an ordered range, for validation tests");
    c.param_bool("enabled", true, "a bool, for validation tests");
    return c;
  }
  explicit ToDouble(const Params& p)
      : scale_(p.get_double("scale")), negate_(p.get_string("mode") == "negate") {}
  void process(Context& ctx) override {
    double v = double(ctx.input<int64_t>(0)) * scale_;
    ctx.output<double>(0, negate_ ? -v : v);
  }

 private:
  double scale_;
  bool negate_;
};

// Throws on every value divisible by `every`.
class FailOn final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"fail_on", "Throws on values divisible by `every` (fault-policy tests)"};
    c.input("a", "int", "value");
    c.output("a", "int", "the value, unchanged");
    c.param_int("every", 10, 1, 1'000'000, "", "divisor");
    return c;
  }
  explicit FailOn(const Params& p) : every_(p.get_int("every")) {}
  void process(Context& ctx) override {
    int64_t a = ctx.input<int64_t>(0);
    if (a % every_ == 0)
      throw std::runtime_error("value " + std::to_string(a) + " is divisible by " + std::to_string(every_));
    ctx.emit(0, ctx.in(0));
  }

 private:
  int64_t every_;
};

// Throws on the values gf::testing::fault_hits() picks ("random" frames, reproducible by seed).
class FailRandom final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"fail_random", "Throws on pseudo-random frames (fault injection; see fault_rule.hpp)"};
    c.input("a", "int", "value");
    c.output("a", "int", "the value, unchanged");
    c.param_double("probability", 0.1, 0, 1, "", "share of frames that throw");
    c.param_int("seed", 0, 0, 1'000'000, "", "which frames");
    return c;
  }
  explicit FailRandom(const Params& p) : p_(p.get_double("probability")), seed_(p.get_int("seed")) {}
  void process(Context& ctx) override {
    const int64_t a = ctx.input<int64_t>(0);
    if (gf::testing::fault_hits(a, seed_, p_))
      throw std::runtime_error("injected fault on value " + std::to_string(a));
    ctx.emit(0, ctx.in(0));
  }

 private:
  double p_;
  int64_t seed_;
};

// counter_source that stalls before frame `stall_at` until `release_file` exists (a camera that stops
// sending). It creates `release_file`.waiting when the stall begins, so a test knows it is stalled without
// timing anything.
class StallSource final : public gf::SourceStage {
 public:
  static Contract contract() {
    Contract c{"stall_source", "Emits 0 .. count-1; before frame stall_at waits until release_file exists"};
    c.output("value", "int", "frame index");
    c.param_int("count", 20, 0, 100'000'000, "frames", "number of frames");
    c.param_int("stall_at", 5, 0, 100'000'000, "", "frame before which it stalls");
    c.param_string("release_file", "", "the stall ends when this file exists; empty = no stall");
    c.mark_source();
    return c;
  }
  explicit StallSource(const Params& p)
      : count_(p.get_int("count")),
        stall_at_(p.get_int("stall_at")),
        release_(p.get_string("release_file")) {}
  bool produce(Context& ctx) override {
    if (i_ >= count_) return false;
    if (i_ == stall_at_ && !release_.empty()) {
      std::ofstream(release_ + ".waiting") << "stalled before frame " << i_ << "\n";
      while (!std::filesystem::exists(release_)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ctx.set_timestamp_ns(1'000'000'000 + i_ * 33'333'333);
    ctx.output<int64_t>(0, i_++);
    return true;
  }
  int64_t frame_count() const override { return count_; }

 private:
  int64_t count_, stall_at_, i_ = 0;
  std::string release_;
};

// Its constructor throws (a stage that cannot start: missing calibration, device busy).
class CtorThrows final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"ctor_throws", "Refuses to start: the constructor throws (fault injection)"};
    c.input("a", "int", "value");
    c.output("a", "int", "never produced");
    return c;
  }
  explicit CtorThrows(const Params&) { throw std::runtime_error("calibration file not found"); }
  void process(Context&) override {}
};

// Stateful: running sum; throws if frames arrive out of timestamp order.
class RunningSum final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"running_sum", "Running sum of its input (stateful; checks timestamp order)"};
    c.input("a", "int", "value");
    c.output("total", "int", "sum so far");
    c.mark_stateful();
    return c;
  }
  explicit RunningSum(const Params&) {}
  void process(Context& ctx) override {
    if (ctx.timestamp_ns() <= last_) throw std::logic_error("frames out of order");
    last_ = ctx.timestamp_ns();
    total_ += ctx.input<int64_t>(0);
    ctx.output<int64_t>(0, total_);
  }

 private:
  int64_t total_ = 0, last_ = INT64_MIN;
};

// Drops odd values (counted as `unsynced`), passes even ones.
class DropOdd final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"drop_odd", "Emits even values, drops odd ones with reason `unsynced`"};
    c.input("a", "int", "value");
    c.output("a", "int", "even values");
    return c;
  }
  explicit DropOdd(const Params&) {}
  void process(Context& ctx) override {
    if (ctx.input<int64_t>(0) % 2) return ctx.drop("unsynced");
    ctx.emit(0, ctx.in(0));
  }
};

// Stateful, delays by one frame; finish() emits the value it still holds.
class DelayOne final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"delay_one",
               "Emits the previous frame's value; flushes the last one at the end of the stream"};
    c.input("a", "int", "value");
    c.output("a", "int", "previous value");
    c.mark_stateful();
    return c;
  }
  explicit DelayOne(const Params&) {}
  void process(Context& ctx) override {
    if (held_) ctx.emit(0, held_);
    held_ = ctx.in(0);
  }
  void finish(Context& ctx) override {
    if (held_) ctx.emit(0, held_);
    held_ = gf::Packet();
  }

 private:
  gf::Packet held_;
};

// probe_enter (stateless) and probe_leave (stateful) count frames between them, independently of the
// executor.
std::atomic<int64_t> g_between{0}, g_max_between{0};
class ProbeEnter final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"probe_enter", "Counts a frame in (in-flight probe)"};
    c.input("a", "int", "value");
    c.output("a", "int", "value");
    c.param_int("delay_us", 0, 0, 1'000'000, "us", "busy-wait per call");
    c.param_int("company_wait_ms", 0, 0, 60'000, "ms",
                "until two frames have been seen between enter and leave at once, a call waits up to this "
                "long for a second frame to enter (so that pipelining shows however busy the machine is)");
    return c;
  }
  explicit ProbeEnter(const Params& p)
      : delay_(p.get_int("delay_us")),
        company_wait_(std::chrono::milliseconds(p.get_int("company_wait_ms"))) {}
  void process(Context& ctx) override {
    int64_t now = ++g_between;
    int64_t m = g_max_between.load();
    while (now > m && !g_max_between.compare_exchange_weak(m, now)) {
    }
    const auto until = std::chrono::steady_clock::now() + company_wait_;
    while (g_max_between.load() < 2 && std::chrono::steady_clock::now() < until) std::this_thread::yield();
    busy_wait_us(delay_);
    ctx.emit(0, ctx.in(0));
  }

 private:
  int64_t delay_;
  std::chrono::steady_clock::duration company_wait_;
};
class ProbeLeave final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"probe_leave", "Counts a frame out; outputs the most frames seen between enter and leave"};
    c.input("a", "int", "value");
    c.output("max_between", "int", "largest number of frames in flight seen so far");
    c.mark_stateful();
    return c;
  }
  explicit ProbeLeave(const Params&) {}
  void process(Context& ctx) override {
    --g_between;
    ctx.output<int64_t>(0, g_max_between.load());
  }
};

// Lists for the map tests. `int_vec` is a sequence type registered by a plugin (as `blobs` is): a map over
// it gets `int` elements.
struct IntVec {
  std::vector<int64_t> v;
};
GF_REGISTER_PORT_TYPE(IntVec, "int_vec", "integers; a sequence of `int` (map tests)",
                      [](const IntVec& x) { return gf::Json(x.v); });
GF_REGISTER_PORT_SEQUENCE(IntVec, "int_vec", int64_t, "int", [](const IntVec& x) { return x.v; });

// n -> [start, start + n) as `int_vec` (or as `list<int>` from `iota_list`).
class Iota final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"iota", "Emits start, start+1, ..., start+n-1 as an int_vec"};
    c.input("n", "int", "how many");
    c.output("values", "int_vec", "the integers");
    c.param_int("start", 0, -1'000'000, 1'000'000, "", "first value");
    return c;
  }
  explicit Iota(const Params& p) : start_(p.get_int("start")) {}
  void process(Context& ctx) override {
    IntVec v;
    for (int64_t i = 0; i < ctx.input<int64_t>(0); ++i) v.v.push_back(start_ + i);
    ctx.output(0, std::move(v));
  }

 private:
  int64_t start_;
};

class IotaList final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"iota_list", "Emits start, start+1, ..., start+n-1 as a list<int>"};
    c.input("n", "int", "how many");
    c.output("values", "list<int>", "the integers");
    c.param_int("start", 0, -1'000'000, 1'000'000, "", "first value");
    return c;
  }
  explicit IotaList(const Params& p) : start_(p.get_int("start")) {}
  void process(Context& ctx) override {
    gf::PacketList l{"int", {}, {}};
    for (int64_t i = 0; i < ctx.input<int64_t>(0); ++i)
      l.push(gf::Packet::make(start_ + i, ctx.timestamp_ns()));
    ctx.output(0, std::move(l));
  }

 private:
  int64_t start_;
};

// Sums the elements of a list<int> that are ok; counts the others.
class SumList final : public gf::Stage {
 public:
  static Contract contract() {
    Contract c{"sum_list", "Sum of the ok elements of a list<int>, and the number of failed ones"};
    c.input("values", "list<int>", "the list");
    c.output("sum", "int", "sum of the ok elements");
    c.output("failed", "int", "number of failed elements");
    return c;
  }
  explicit SumList(const Params&) {}
  void process(Context& ctx) override {
    const auto& l = ctx.input<gf::PacketList>(0);
    int64_t sum = 0, failed = 0;
    for (std::size_t i = 0; i < l.size(); ++i)
      if (l.ok(i))
        sum += l.get<int64_t>(i);
      else
        ++failed;
    ctx.output<int64_t>(0, sum);
    ctx.output<int64_t>(1, failed);
  }
};

void register_stages(gf::Registry* r) {
  g_between = 0;
  g_max_between = 0;
  r->add<CounterSource>();
  r->add<Add>();
  r->add<Add2>();
  r->add<ToDouble>();
  r->add<FailOn>();
  r->add<FailRandom>();
  r->add<StallSource>();
  r->add<CtorThrows>();
  r->add<RunningSum>();
  r->add<DropOdd>();
  r->add<DelayOne>();
  r->add<ProbeEnter>();
  r->add<ProbeLeave>();
  r->add<Iota>();
  r->add<IotaList>();
  r->add<SumList>();
}

}  // namespace

GF_PLUGIN("testing", "1.0.0", register_stages)
