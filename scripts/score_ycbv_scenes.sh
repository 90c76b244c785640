#!/usr/bin/env bash
# Run a cylinder graph over frames 1-20 of the five YCB-Video example scenes (0000, 0001, 0002, 0049, 0050;
# 100 real Asus Xtion frames, 40 red cylinder targets: the mug of 0000 and the soup can of 0050) and score
# it with score_cylinders.py: per scene and in all, targets found and false cylinders. The check on real
# frames that tests/data is too small for: run it before and after a change to the cylinder graphs.
#
#   scripts/score_ycbv_scenes.sh <git dir of carlocolizzi/YCB-Video_Augmented_Dataset> [graph] [out dir]
#
# graph defaults to graphs/find_cylinders.json, out dir to out/ycbv_scenes (the converted frames are kept
# in <out>/frames and reused). The data's licence and provenance: scripts/realdata_sets.sh. Run from the
# repository's root after `make build`.
set -euo pipefail
SRC_GIT=${1:?usage: $0 <git dir of carlocolizzi/YCB-Video_Augmented_Dataset> [graph] [out dir]}
GRAPH=${2:-graphs/find_cylinders.json}
OUT=${3:-out/ycbv_scenes}
COMMIT=e1050ed
HERE=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3
BIN=${GRASPFLOW:-build/bin/graspflow}
SCENES="0000 0001 0002 0049 0050"
FRAMES=$(seq -f "%06g" 1 20 | paste -sd,)

full=$(git --git-dir="$SRC_GIT" rev-parse "$COMMIT^{commit}")
mkdir -p "$OUT/frames"
for s in $SCENES; do
  [[ -f "$OUT/frames/$s/truth.json" ]] && continue
  src=$(mktemp -d)
  mkdir -p "$src/scene" "$src/models"
  for f in $(seq -f "%06g" 1 20); do
    for k in color.png depth.png label.png meta.mat; do
      git --git-dir="$SRC_GIT" show "$full:Example-Scenes/$s/$f-$k" >"$src/scene/$f-$k"
    done
  done
  for m in $(git --git-dir="$SRC_GIT" ls-tree --name-only "$full" models/); do
    git --git-dir="$SRC_GIT" cat-file -e "$full:$m/points.xyz" 2>/dev/null || continue
    mkdir -p "$src/$m"
    git --git-dir="$SRC_GIT" show "$full:$m/points.xyz" >"$src/$m/points.xyz"
  done
  "$PY" "$HERE/ycbv_to_tum.py" --scene "$src/scene" --models "$src/models" --frames "$FRAMES" \
    --out "$OUT/frames/$s" >/dev/null
  rm -rf "$src"
done

found=0 targets=0 false_pos=0
printf '%-6s %8s %8s\n' scene found false
for s in $SCENES; do
  mkdir -p "$OUT/run/$s"
  "$BIN" run "$GRAPH" --stream "$OUT/frames/$s" --out "$OUT/run/$s" >"$OUT/run/$s/run.log" 2>&1 ||
    { echo "error: graspflow run failed on scene $s, see $OUT/run/$s/run.log" >&2; exit 1; }
  report="$OUT/run/$s/score.txt"
  "$PY" "$HERE/score_cylinders.py" --truth "$OUT/frames/$s/truth.json" \
    --outputs "$OUT/run/$s/outputs.jsonl" >"$report" 2>&1 || true
  f=$(grep -c ' found:' "$report" || true)
  n=$(grep -c 'NOT FOUND' "$report" || true)
  p=$(grep -c 'FALSE POSITIVE' "$report" || true)
  printf '%-6s %8s %8s\n' "$s" "$f/$((f + n))" "$p"
  found=$((found + f)) targets=$((targets + f + n)) false_pos=$((false_pos + p))
done
printf '%-6s %8s %8s\n' all "$found/$targets" "$false_pos"
echo "per-frame reports: $OUT/run/<scene>/score.txt"
