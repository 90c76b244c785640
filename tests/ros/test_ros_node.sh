#!/bin/bash
# The node on a real master: in a private network namespace (nothing listens beyond its loopback), a
# roscore, `graspflow ros graphs/top_grasp.json`, a Python subscriber of the node's grasps, and `rosbag
# play --wait-for-subscribers` of a simulated recording converted to a bag. The subscriber must receive
# every grasp, equal (stamp, position, orientation) to `graspflow run` on the same bag, and the node's own
# outputs.jsonl must equal run's line for line. Every process is stopped by its PID (trap). Exit 77 (ctest:
# skipped) only when a daemon cannot start here, with its log printed.
# With GF_ROS_BENCH_OUT=FILE (make bench: build/bench/bench_ros_node) it measures the latency the node adds
# over the embedded graph instead, on 90 frames whose depth stamps equal the colour stamps (so that `sync`
# pairs each frame as soon as both images are in, rather than waiting for the next frame), and writes
# ros_node_overhead_ms to FILE. Timing never decides whether the test passes.
#   test_ros_node.sh BUILD_DIR SOURCE_DIR
set -u
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$2" && pwd)
if [ "${GF_IN_NETNS:-}" != 1 ]; then
  if ! unshare -n true 2>/dev/null; then
    echo "SKIP: cannot make a private network namespace here (unshare -n: $(unshare -n true 2>&1))"
    exit 77
  fi
  exec unshare -n env GF_IN_NETNS=1 bash "$0" "$@"
fi
ip link set lo up || { echo "SKIP: cannot bring up loopback in the namespace"; exit 77; }

G=$BUILD/bin/graspflow
PY=/usr/bin/python3
W=$(mktemp -d /tmp/gf_ros_node.XXXXXX)
PORT=11391
export ROS_MASTER_URI=http://127.0.0.1:$PORT ROS_IP=127.0.0.1 ROS_HOME=$W/ros_home ROS_LOG_DIR=$W/ros_log
export GRASPFLOW_PLUGIN_PATH=
# Only this shell's jobs that still run are stopped: a PID that was already waited for may belong to
# another process by now (PIDs are reused), so the trap never signals a remembered number blindly.
cleanup() {
  local p live
  live=$(jobs -pr)
  for p in $live; do kill -INT "$p" 2>/dev/null; done
  for p in $live; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
    wait "$p" 2>/dev/null
  done
  rm -rf "$W"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
# wait_for SECONDS CMD...: until CMD succeeds
wait_for() { local n=$(( $1 * 10 )); shift; for _ in $(seq $n); do "$@" && return 0; sleep 0.1; done; return 1; }

# 1. A recording and what `graspflow run` makes of it.
FRAMES=24
BENCH=${GF_ROS_BENCH_OUT:-}
[ -n "$BENCH" ] && FRAMES=90
$G sim "$SRC/examples/worlds/two_cylinders.json" --out "$W/rec" --frames $FRAMES --seed 7 2>"$W/sim.log" ||
  { cat "$W/sim.log"; fail "sim"; }
if [ -n "$BENCH" ]; then  # depth at the colour stamps: sync decides each pair at once
  paste -d' ' <(grep -v '^#' "$W/rec/rgb.txt" | cut -d' ' -f1) <(grep -v '^#' "$W/rec/depth.txt" | cut -d' ' -f2) \
    >"$W/depth.txt" && mv "$W/depth.txt" "$W/rec/depth.txt"
fi
$G convert "$W/rec" "$W/rec.bag" 2>"$W/convert.log" || { cat "$W/convert.log"; fail "convert"; }
$G run "$SRC/graphs/top_grasp.json" --stream "$W/rec.bag" --out "$W/run" 2>"$W/run.log" ||
  { cat "$W/run.log"; fail "run"; }
EXPECTED=$(grep -c '"mode":"top"\|"mode":"side"' "$W/run/outputs.jsonl")
[ "$EXPECTED" -ge 20 ] || fail "run planned only $EXPECTED grasps on $FRAMES frames"

# 2. The master.
roscore -p $PORT >"$W/roscore.log" 2>&1 &
if ! wait_for 20 rostopic list >/dev/null 2>&1; then
  echo "SKIP: roscore did not come up on port $PORT within 20 s; its log:"
  cat "$W/roscore.log"
  exit 77
fi

# Whether the node decides every image as `run` does must not depend on how fast this machine is: its
# queue holds every event of the bag (EVENTS), an image may wait 2 s for its CameraInfo and pose, the player
# stays alive after the bag's end (a player that exits loses what it has not yet written to its sockets,
# as a slow node sees at -r 40), and Ctrl-C comes only once the node's /diagnostics say every image is
# received and none waits (wait_decided.py).
EVENTS=$((2 * FRAMES))
LIVE=(--set source.queue_size=$EVENTS --set source.pose_wait_ms=2000)
# play NODE NODE_LOG PLAY_LOG [rosbag play args]...: plays the bag into NODE until NODE has decided every image
play() {
  local node=$1 node_log=$2 play_log=$3 p
  shift 3
  rosbag play --wait-for-subscribers --keep-alive -q "$W/rec.bag" "$@" >"$play_log" 2>&1 &
  p=$!
  $PY "$SRC/tests/ros/wait_decided.py" "$node" $EVENTS 120 ||
    { cat "$play_log" "$node_log"; fail "$node never decided every image of rosbag play $*"; }
  kill -INT $p
  wait $p
}

# 3. The node, then the subscriber (it waits until it is connected to the node's ~grasp).
T0=$(date +%s.%N)
$G ros "$SRC/graphs/top_grasp.json" "${LIVE[@]}" --out "$W/node" >"$W/node.log" 2>&1 &
NODE=$!
$PY "$SRC/tests/ros/grasp_listener.py" "$W/grasps.jsonl" /graspflow /camera/rgb/image_color >"$W/listener.log" 2>&1 &
LISTENER=$!
wait_for 30 test -e "$W/grasps.jsonl.ready" || { cat "$W/node.log" "$W/listener.log"; fail "listener never connected"; }

# 4. Play the bag once the node subscribes to every topic in it; once the node has decided every image,
# Ctrl-C it.
play /graspflow "$W/node.log" "$W/play.log"
T1=$(date +%s.%N)
kill -INT $NODE
for _ in $(seq 200); do kill -0 $NODE 2>/dev/null || break; sleep 0.1; done
kill -0 $NODE 2>/dev/null && { cat "$W/node.log"; fail "the node did not end within 20 s of SIGINT"; }
wait $NODE
NODE_RC=$?
[ $NODE_RC = 0 ] || { cat "$W/node.log"; fail "node exit code $NODE_RC"; }
received_all() { [ "$(wc -l <"$W/grasps.jsonl")" -ge "$EXPECTED" ]; }
wait_for 10 received_all
sleep 0.5
kill -TERM $LISTENER
wait $LISTENER
cat "$W/node.log"

# 5. Every grasp received, equal to run's; the node's outputs equal run's frame by frame.
$PY - "$W/run/outputs.jsonl" "$W/grasps.jsonl" "$W/node/outputs.jsonl" "$W/grasps.jsonl.counts" \
  "$W/node/summary.json" "$BENCH" <<'PYEOF' || exit 1
import json, statistics, sys
run = [json.loads(l) for l in open(sys.argv[1])]
got = [json.loads(l) for l in open(sys.argv[2])]
node = open(sys.argv[3]).read().splitlines()
counts = json.load(open(sys.argv[4]))
want = [(round(r["t"] * 1e9), r["outputs"]["grasp"]) for r in run if r["outputs"]["grasp"]["mode"] != "none"]
print(f"grasps: run {len(want)}, received {len(got)}; node frames {len(node)}, run frames {len(run)}; "
      f"markers {counts['markers']}, diagnostics {counts['diagnostics']} (stages {counts['diagnostic_stages']})")
ok = len(want) == len(got)
for (t, g), m in zip(want, got):
    same = (abs(m["stamp_ns"] - t) <= 1000 and m["p"] == g["point_m"] and m["frame_id"] == "world"
            and max(abs(a - b) for a, b in zip(m["q_xyzw"], g["approach"]["q_xyzw"])) < 1e-12)
    if not same:
        print("differs:", t, g, m)
        ok = False
same_lines = sum(a == b for a, b in zip(open(sys.argv[1]).read().splitlines(), node))
print(f"node outputs.jsonl lines equal to run's: {same_lines} of {len(run)}")
ok = ok and same_lines == len(run) == len(node)
ok = ok and counts["diagnostics"] >= 1 and counts["diagnostic_stages"] >= 10
# Latency: image on the wire -> grasp on the wire, against the graph's own stages in the same node.
lat = counts["latency_ms"]
graph_ms = sum(n["p50_us"] for n in json.load(open(sys.argv[5]))["nodes"]
               if n["stage"] not in ("ros_source", "sync")) * 1e-3
if lat:
    p50 = statistics.median(lat)
    print(f"latency image -> grasp: p50 {p50:.2f} ms, max {max(lat):.2f} ms over {len(lat)} grasps; "
          f"graph stages (sum of p50) {graph_ms:.2f} ms; node overhead {p50 - graph_ms:.2f} ms")
    if sys.argv[6]:
        with open(sys.argv[6], "w") as f:
            json.dump({"ros_node_overhead_ms": round(p50 - graph_ms, 3), "ros_node_latency_ms_p50": round(p50, 3),
                       "ros_node_graph_ms_p50": round(graph_ms, 3), "ros_node_frames": len(lat)}, f, indent=2)
sys.exit(0 if ok else 1)
PYEOF
echo "phase 1: $EXPECTED grasps received and equal to graspflow run; $(awk "BEGIN{print $T1-$T0}") s from node start to every image decided"
[ -n "$BENCH" ] && exit 0

# 6. Remapped topics and private params: the bag's colour topic played as /cam/rgb, the node told with
# from:=to, its graph and source params set on the parameter server (~detect/min_area_px, ~source/queue_size):
# the node's outputs equal `run --set detect.min_area_px=...` line for line.
$G run "$SRC/graphs/top_grasp.json" --stream "$W/rec.bag" --set detect.min_area_px=100000 --out "$W/run2" \
  2>"$W/run2.log" || { cat "$W/run2.log"; fail "run --set"; }
rosparam set /gf2/detect/min_area_px 100000 && rosparam set /gf2/source/queue_size $EVENTS &&
  rosparam set /gf2/source/pose_wait_ms 2000 || fail "rosparam set"
$G ros "$SRC/graphs/top_grasp.json" --name gf2 --out "$W/node2" /camera/rgb/image_color:=/cam/rgb \
  >"$W/node2.log" 2>&1 &
NODE2=$!
play /gf2 "$W/node2.log" "$W/play2.log" /camera/rgb/image_color:=/cam/rgb
kill -INT $NODE2
wait $NODE2 || { cat "$W/node2.log"; fail "node 2 exit code"; }
cat "$W/node2.log"
grep -qx "ros: private param detect.min_area_px=100000" "$W/node2.log" || fail "private param detect/min_area_px not applied"
grep -qx "ros: private param source.queue_size=$EVENTS" "$W/node2.log" || fail "private param source/queue_size not applied"
cmp -s "$W/run2/outputs.jsonl" "$W/node2/outputs.jsonl" || fail "node 2's outputs differ from run --set's"
N2=$(wc -l <"$W/node2/outputs.jsonl")
G2=$(grep -c '"mode":"top"' "$W/node2/outputs.jsonl")
[ "$N2" = $FRAMES ] || fail "node 2 delivered $N2 of $FRAMES frames"
[ "$G2" != "$EXPECTED" ] || fail "min_area_px 100000 changed nothing ($G2 grasps), so it proves nothing"
echo "phase 2: remapped and with private params: $N2 frames equal to run --set's ($G2 top grasps, $EXPECTED without)"

# 7. A graph that falls behind: find_cylinders, a queue of one event, the bag played 40 times faster. Every
# event of the bag reaches the node and is either a source frame or counted as `overflow` (none lost uncounted); how
# many overflow depends on the machine, so it is reported, not asserted.
$G ros "$SRC/graphs/find_cylinders.json" --name gf3 --set source.queue_size=1 --set source.pose_wait_ms=2000 --out "$W/node3" >"$W/node3.log" 2>&1 &
NODE3=$!
play /gf3 "$W/node3.log" "$W/play3.log" -r 40
kill -INT $NODE3
wait $NODE3 || { cat "$W/node3.log"; fail "node 3 exit code"; }
tail -n 1 "$W/node3.log"
$PY - "$W/node3/summary.json" $EVENTS <<'PYEOF' || { cat "$W/node3.log"; fail "overflow accounting"; }
import json, sys
s = json.load(open(sys.argv[1]))
src = next(n for n in s["nodes"] if n["node"] == "source")
overflow = src["dropped"].get("overflow", 0)
print(f"phase 3: {s['frames']} source frames + {overflow} overflow = {s['frames'] + overflow} of {sys.argv[2]} events; "
      f"{s['delivered']} frames delivered")
sys.exit(0 if s["frames"] + overflow == int(sys.argv[2]) else 1)
PYEOF
echo "PASS"
