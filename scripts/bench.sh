#!/usr/bin/env bash
# Runs every benchmark in BUILD/bench and merges their figures into OUT/bench.json (one key per figure).
set -euo pipefail
build=${1:-build}
out=${2:-out/bench}
mkdir -p "$out/parts"
export GRASPFLOW_BENCH_OUT="$(cd "$out" && pwd)/parts"
rm -f "$GRASPFLOW_BENCH_OUT"/*.json
status=0
for b in "$build"/bench/bench_*; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b")"
  "$b" || { echo "benchmark $(basename "$b") failed"; status=1; }
done
/usr/bin/python3 - "$GRASPFLOW_BENCH_OUT" "$out/bench.json" <<'PY'
import json, os, sys
parts, dest = sys.argv[1], sys.argv[2]
merged = {}
for f in sorted(os.listdir(parts)):
    if f.endswith(".json"):
        with open(os.path.join(parts, f)) as fh:
            merged.update(json.load(fh))
tmp = dest + ".tmp"
with open(tmp, "w") as fh:
    json.dump(merged, fh, indent=2, sort_keys=True)
    fh.write("\n")
os.replace(tmp, dest)
print(f"bench: {len(merged)} figures in {dest}")
PY
exit $status
