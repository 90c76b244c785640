# The front door. `make demo` and `make test` do all the set-up on a fresh Debian 12 machine (as root):
# missing Debian packages are installed with apt-get (once; a second run installs nothing), the project
# is configured and built, then the demo or the whole test suite runs.
#
#   make demo      install deps, build, run the main job on an embedded default
#   make test      install deps, build, run every test through ctest
#   make check     make test, then the whole suite under ASan+UBSan (build-asan), then TSan on
#                  the scheduler tests and a 2-thread run of a shipped graph (build-tsan)
#   make fuzz      every libFuzzer target for SECONDS each (default 600), one after the other
#   make soak      20,000 simulated frames through graphs/top_grasp.json, 2 threads vs 1, memory sampled
#   make bench     install deps, build, run the benchmarks; figures in out/bench/bench.json
#   make install PREFIX=/opt/graspflow
#   make format    clang-format every source file

BUILD    ?= build
PREFIX   ?= /usr/local
JOBS     ?= $(shell nproc)
PRESET_FLAGS ?= -DCMAKE_BUILD_TYPE=Release
# ccache (a Debian package the deps step installs) keeps rebuilds and fresh clones on this machine fast;
# CCACHE_BASEDIR makes its hits independent of where the clone lives; CCACHE_NOHASHDIR too for the builds with
# debug info (the asan and tsan presets' -g1, the fuzzers' -gline-tables-only), whose hash otherwise holds the
# build folder, so a fresh clone elsewhere rebuilt them from scratch (their reports name sources relatively).
LAUNCHER := -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1

DEB_PACKAGES := build-essential cmake ninja-build pkg-config git \
  libopencv-dev libpcl-dev libeigen3-dev libtbb-dev nlohmann-json3-dev libcli11-dev \
  libgtest-dev libgmock-dev libbenchmark-dev python3-matplotlib python3-numpy python3-pil clang libclang-rt-14-dev clang-format graphviz \
  liboctomap-dev libompl-dev ccache slurm-wlm munge \
  libroscpp-dev librosbag-storage-dev libstd-msgs-dev libsensor-msgs-dev libgeometry-msgs-dev \
  libtf2-dev libtf2-ros-dev libtf2-msgs-dev libvisualization-msgs-dev libdiagnostic-msgs-dev \
  python3-roslaunch python3-rostopic python3-sensor-msgs python3-geometry-msgs python3-tf2-msgs \
  python3-visualization-msgs python3-diagnostic-msgs

.PHONY: all deps configure build demo test check asan tsan fuzz soak bench install format clean

all: build

deps:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" != 0 ]; then echo "error: run as root (or install:$$missing)"; exit 1; fi; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(BUILD)/build.ninja: | deps
	cmake -S . -B $(BUILD) -G Ninja $(PRESET_FLAGS) $(LAUNCHER)

configure: deps $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	@./scripts/demo.sh $(BUILD)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 1500

# Sanitizer builds use the presets (-O1, no benchmarks) and ccache. ASan/UBSan abort on the first report;
# the fuzzers already ran under ASan in `make test`, so fuzz_smoke is not repeated there.
SAN_ENV := ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitizers/lsan.supp:print_suppressions=0
check: test asan tsan

asan: deps
	cmake --preset asan $(LAUNCHER) >/dev/null
	cmake --build build-asan -j $(JOBS)
	cd build-asan && $(SAN_ENV) ctest --output-on-failure -j $(JOBS) -E fuzz_smoke --timeout 1500

tsan: build
	@./scripts/tsan.sh $(BUILD) build-tsan $(JOBS)

SECONDS ?= 600
fuzz: build
	bash tests/fuzz/run_fuzz_smoke.sh $(CURDIR) $(BUILD)/fuzz $(CURDIR)/tests/data $(SECONDS) $(CURDIR)/$(BUILD)/plugins

soak: build
	GF_SOAK_FRAMES=20000 $(BUILD)/tests/test_soak

bench: build
	@mkdir -p out/bench
	@./scripts/bench.sh $(BUILD) out/bench

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

format:
	@find core stages plugins apps tests examples \( -name '*.cpp' -o -name '*.hpp' \) -print0 | xargs -0 clang-format -i

clean:
	rm -rf $(BUILD) out
