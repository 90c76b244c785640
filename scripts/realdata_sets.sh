#!/usr/bin/env bash
# Rebuild the real YCB-Video frame sets (TUM layout + truth.json) from a git copy of
# github.com/carlocolizzi/YCB-Video_Augmented_Dataset (commit e1050ed, see below).
#
#   scripts/realdata_sets.sh <git dir of that repository> [out dir, default out/realdata]
#
# The frames are YCB-Video data (Xiang et al., RSS 2018), released under the MIT licence by the dataset's
# first author (YCB_Video_toolbox README, commit 07f471a: "The YCB-Video dataset is released under the MIT
# License"); the carrying repository has no licence file of its own and only the dataset's files are used.
# The four sets this writes are committed in tests/data (README.txt and LICENSE.txt beside each).
set -euo pipefail
SRC_GIT=${1:?usage: $0 <git dir of carlocolizzi/YCB-Video_Augmented_Dataset> [out dir]}
OUT=${2:-out/realdata}
COMMIT=e1050ed
HERE=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
mkdir -p "$TMP/src/models" "$OUT"
full=$(git --git-dir="$SRC_GIT" rev-parse "$COMMIT^{commit}")

# One frame per scene: colour, depth, label, meta; plus the model points of the objects in them.
extract() {  # <path in repo>
  mkdir -p "$TMP/src/$(dirname "$1")"
  git --git-dir="$SRC_GIT" show "$full:$1" >"$TMP/src/$1"
}
for s in 0000 0001 0049 0050; do
  for k in color.png depth.png label.png meta.mat; do extract "Example-Scenes/$s/000001-$k"; done
done
# Two later frames of the same videos (the camera has moved a little; the sensor noise is new).
for sf in 0000/000015 0050/000010; do
  for k in color.png depth.png label.png meta.mat; do extract "Example-Scenes/$sf-$k"; done
done
for m in 002_master_chef_can 003_cracker_box 004_sugar_box 005_tomato_soup_can 006_mustard_bottle \
  007_tuna_fish_can 009_gelatin_box 010_potted_meat_can 011_banana 024_bowl 025_mug 035_power_drill \
  061_foam_brick; do
  extract "models/$m/points.xyz"
done

conv() {  # <set name> <scene> [--not-annotated TEXT]... (frame 000001, or $FRAME)
  local name=$1 scene=$2
  shift 2
  rm -rf "${OUT:?}/$name"
  "$PY" "$HERE/ycbv_to_tum.py" --scene "$TMP/src/Example-Scenes/$scene" --models "$TMP/src/models" \
    --frames "${FRAME:-000001}" --out "$OUT/$name" --source-root "$TMP/src" --overlay "$OUT/$name.truth.png" "$@"
}
readme() {  # <set name> <what is in the frame> <use>
  "$PY" - "$OUT/$1" "$2" "$3" "$full" <<'PYEOF'
import json, sys
d, what, use, commit = sys.argv[1:5]
src = json.load(open(d + "/sources.json"))
t = json.load(open(d + "/truth.json"))
lines = ["%s -- one real YCB-Video RGB-D frame (Asus Xtion Pro Live, 640x480), TUM layout" % d.rstrip("/").split("/")[-1], "",
         "Use      : " + use,
         "Scene    : " + what,
         "Source   : github.com/carlocolizzi/YCB-Video_Augmented_Dataset, commit " + commit + ",",
         "           files (path, sha256):"]
lines += ["             %s  %s" % (f["path"], f["sha256"]) for f in src["files"]]
lines += ["Data     : YCB-Video dataset, Y. Xiang, T. Schmidt, V. Narayanan, D. Fox, 'PoseCNN', RSS 2018",
          "           (rse-lab.cs.washington.edu/projects/posecnn). Object models: YCB object set (Calli et al.).",
          "LICENCE  : MIT (the YCB-Video dataset: 'released under the MIT License', YCB_Video_toolbox README by",
          "           Y. Xiang, commit 07f471a). The carrying repository's own files are not used.",
          "Format   : rgb/<stamp>.png = the dataset's colour PNG, bytes unchanged (8-bit RGB).",
          "           depth/<stamp>.png = uint16 millimetres (dataset value / 10), 0 = missing, registered to colour.",
          "           camera.json: the dataset's intrinsics, depth_scale 1000 (units per metre).",
          "           truth.json: see scripts/ycbv_to_tum.py (format graspflow-truth-1).",
          "Truth    :"]
for o in t["frames"][0]["objects"]:
    s = "  %-20s %-8s %-6s visible %5d px%s" % (o["name"], o["class"], o["colour"], o["visible_px"],
                                                  ", touches the border" if o["touches_border"] else "")
    if o["class"] == "cylinder":
        s += "\n%s centre %s m, axis %s, radius %.1f mm, length %.1f mm" % (
            " " * 25, o["center_m"], o["axis"], 1000 * o["radius_m"], 1000 * o["length_m"])
    lines.append(s)
for n in t["not_annotated"]:
    lines.append("  not annotated: " + n)
lines += ["Derived  : cylinder centre/axis/radius/length = the dataset's model->camera pose applied to a circle",
          "           fitted (RANSAC + least squares, fixed seed) to the YCB model's points.xyz on the model axis",
          "           whose cross-section is circular; radius = outer wall in the middle 70% of the height (no rims,",
          "           no caps, no handle), length = model extent along the axis, centre = mid-height on the axis."]
open(d + "/README.txt", "w").write("\n".join(lines) + "\n")
PYEOF
}

conv ycbv_0050_soup 0050 \
  --not-annotated "a red Cheez-It box on the shelf behind the table (top left), partly cut by the top border"
conv ycbv_0001_chefcan 0001
conv ycbv_0049_bowl 0049 \
  --not-annotated "the laptop box the objects stand on: black with a red stripe (right) and red print" \
  --not-annotated "a cardboard box and a red/yellow toy at the back (top right)"
conv ycbv_0000_mug 0000 \
  --not-annotated "a keyboard, cables and white paper at the back; no other red object"
FRAME=000015 conv ycbv_0000_mug_f15 0000 \
  --not-annotated "a keyboard, cables and white paper at the back; no other red object"
FRAME=000010 conv ycbv_0050_soup_f10 0050 \
  --not-annotated "a red Cheez-It box on the shelf behind the table (top left), partly cut by the top border"
readme ycbv_0050_soup \
  "a chequered table: red tomato soup can standing (partly hidden by a mustard bottle), red cracker box, red/black power drill, banana, mustard bottle" \
  "development: a red can among a red box and a red drill"
readme ycbv_0001_chefcan \
  "white table: blue master chef can standing at the image bottom, red cracker box, sugar box, mustard bottle" \
  "development: a non-red cylinder (blue) and a red box that must not be reported as a red cylinder"
readme ycbv_0049_bowl \
  "objects on a laptop box: tuna can (short blue cylinder), potted meat can, sugar box on a red bowl, red stripe" \
  "development: red things that are not cylinders (bowl, stripe); a short non-red can"
readme ycbv_0000_mug \
  "dark desk: red enamel mug standing (partly hidden by a red foam brick), red/white gelatin box" \
  "HELD OUT: not for development or tuning; run it only to check a finished graph (a red cylinder among red boxes)"
readme ycbv_0000_mug_f15 \
  "frame 000015 of ycbv_0000_mug's video: the red mug behind the red foam brick, the gelatin box" \
  "HELD OUT until session 13 (2026-12-23), which ran it once to check outline_fit (it showed the colour-depth offset)"
readme ycbv_0050_soup_f10 \
  "frame 000010 of ycbv_0050_soup's video: the soup can behind the mustard bottle, the cracker box, the drill" \
  "HELD OUT until session 13 (2026-12-23), which ran it once: the can's axis is fitted 8.9 deg off"
cat >"$OUT/README.txt" <<EOF2
Real YCB-Video frames in TUM layout with truth.json, made by scripts/realdata_sets.sh from
github.com/carlocolizzi/YCB-Video_Augmented_Dataset at $full.
LICENCE: MIT (YCB-Video, see each README.txt); the same sets are in tests/data with their LICENSE.txt.
  ycbv_0050_soup     development  red soup can among a red box and a red drill
  ycbv_0001_chefcan  development  blue can, red box (no red cylinder)
  ycbv_0049_bowl     development  red bowl and red stripe, a blue tuna can (no red cylinder)
  ycbv_0000_mug      HELD OUT     red mug among red boxes: not for development or tuning
  ycbv_0000_mug_f15  later frame  the same video, frame 000015 (run once, by session 13)
  ycbv_0050_soup_f10 later frame  the same video as ycbv_0050_soup, frame 000010 (run once, by session 13)
Score a run:  scripts/score_cylinders.py --truth SET/truth.json --outputs RUN/outputs.jsonl
EOF2
echo "sets written to $OUT (source commit $full)"
