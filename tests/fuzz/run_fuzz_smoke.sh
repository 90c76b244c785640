#!/usr/bin/env bash
# Fuzz smoke for `make test` and the longer `make fuzz`: builds the libFuzzer targets with clang
# (standalone/: the parser sources, and core for fuzz_graph, with ASan + UBSan) and runs each for SECONDS,
# one after the other. Exit 77, which ctest reports as skipped, when clang++ or libFuzzer is missing.
#   run_fuzz_smoke.sh SOURCE_ROOT BUILD_DIR TEST_DATA [SECONDS] [PLUGIN_DIR]
# PLUGIN_DIR is the suite's build/plugins (fuzz_graph validates against the real plugins). Every target's
# executions and new units go to BUILD_DIR/fuzz_stats.txt; a crash input stays in BUILD_DIR/crash_*.
set -euo pipefail
src=$1 out=$2 data=$3 secs=${4:-20} plugins=${5:-}

if ! command -v clang++ >/dev/null 2>&1; then
  echo "fuzz_smoke: skipped: clang++ not found (apt-get install clang to run the fuzzers)"
  exit 77
fi
mkdir -p "$out"
probe="$out/probe.cpp"
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' > "$probe"
if ! clang++ -fsanitize=fuzzer "$probe" -o "$out/probe" >/dev/null 2>&1; then
  echo "fuzz_smoke: skipped: clang++ cannot link libFuzzer (-fsanitize=fuzzer)"
  exit 77
fi

gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$src/tests/fuzz/standalone" -B "$out/build" "${gen[@]}" -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_C_COMPILER=clang "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DGF_SOURCE_DIR="$src" \
  >"$out/configure.log" 2>&1 ||
  { cat "$out/configure.log"; exit 1; }
cmake --build "$out/build" -j2 >"$out/build.log" 2>&1 || { tail -50 "$out/build.log"; exit 1; }

: >"$out/fuzz_stats.txt"
run() {  # name, max_len, dictionary or "", seed folders...
  local name=$1 max_len=$2 dict=$3; shift 3
  local bin="$out/build/$name"
  [ -x "$bin" ] || { echo "fuzz_smoke: $name not built (its sources are absent)"; return 0; }
  local corpus="$out/corpus_$name"
  mkdir -p "$corpus"
  local extra=()
  [ -n "$dict" ] && extra+=(-dict="$src/tests/fuzz/dict/$dict")
  echo "fuzz_smoke: $name for ${secs}s"
  # The first folder collects new inputs; the seed folders are only read.
  "$bin" -max_total_time="$secs" -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len="$max_len" -timeout=20 \
    -print_final_stats=1 "${extra[@]}" -artifact_prefix="$out/crash_${name}_" "$corpus" "$@" >"$out/$name.log" 2>&1 ||
    { tail -60 "$out/$name.log"; echo "fuzz_smoke: $name FAILED (crash input in $out)"; exit 1; }
  local execs units
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/$name.log")
  units=$(sed -n 's/^stat::new_units_added: *//p' "$out/$name.log")
  echo "fuzz_smoke: $name ${secs}s: $execs executions, $units new units"
  echo "$name seconds=$secs execs=$execs new_units=$units" >>"$out/fuzz_stats.txt"
}
only=${GF_FUZZ_ONLY:-}  # e.g. GF_FUZZ_ONLY=fuzz_pcd runs one target
want() { [ -z "$only" ] || [ "$only" = "$1" ]; }
want fuzz_tum_index && run fuzz_tum_index 4096 "" "$src/tests/fuzz/corpus/tum_index" "$data/tum_depth_txt_sample"
want fuzz_world && run fuzz_world 4096 world.dict "$src/tests/fuzz/corpus/world" "$src/examples/worlds"
want fuzz_camera && run fuzz_camera 2048 camera.dict "$src/tests/fuzz/corpus/camera"
want fuzz_pcd && run fuzz_pcd 4096 "" "$src/tests/fuzz/corpus/pcd"
want fuzz_image && run fuzz_image 4096 "" "$src/tests/fuzz/corpus/image"
if want fuzz_graph || want fuzz_subgraph; then
  if [ -n "$plugins" ] && [ -d "$plugins" ]; then
    export GF_FUZZ_PLUGIN_DIR="$plugins"
    want fuzz_graph && run fuzz_graph 8192 graph.dict "$src/tests/fuzz/corpus/graph" "$src/graphs" \
      "$src/examples/graphs" "$src/tests/core/graphs_bad"
    want fuzz_subgraph && run fuzz_subgraph 16384 subgraph.dict "$src/tests/fuzz/corpus/subgraph" "$src/graphs"
  else
    echo "fuzz_smoke: fuzz_graph and fuzz_subgraph need the plugins folder of a build (5th argument)"; exit 1
  fi
fi
echo "fuzz_smoke: passed"
