#!/usr/bin/env bash
# What `make demo` runs: the autonomous grasp mission on the embedded default world (two cylinders lying on
# the floor, two standing near a shelf edge, one standing far from any edge, a blue distractor), with
# perfect odometry; the state log goes to the terminal, the report (JSON, log, overlays of each decision,
# a top view of the flight) to out/demo/.
set -euo pipefail
build=${1:-build}
out=${2:-out/demo}
"$build/bin/graspflow" mission --out "$out"
echo
echo "mission report: $out/report.json (state log $out/log.txt, flight path $out/flight_path.png, overlays in $out/overlays/)"
