#!/usr/bin/python3
"""Subscribes to the node's grasps, markers and /diagnostics; writes every grasp as one JSON line to OUT
(stamp in ns, position, orientation xyzw, frame_id) and counts of the other topics to OUT.counts when it
is stopped (SIGINT/SIGTERM). Touches OUT.ready once it is connected to the node's ~grasp publisher.
With a third argument (the colour topic) it also records when each colour image and the grasp of the same
stamp arrived here: OUT.counts gets "latency_ms", one per grasp (the node's latency, image on the wire to
grasp on the wire, both seen by this one process)."""
import json
import signal
import sys
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from visualization_msgs.msg import MarkerArray

out_path, node = sys.argv[1], sys.argv[2]
out = open(out_path, "w")
counts = {"grasps": 0, "markers": 0, "diagnostics": 0, "diagnostic_stages": 0, "latency_ms": []}
rgb_arrival = {}


def on_rgb(m):
    rgb_arrival[m.header.stamp.to_nsec()] = time.monotonic()


def on_grasp(m):
    now = time.monotonic()
    t = rgb_arrival.get(m.header.stamp.to_nsec())
    if t is not None:
        counts["latency_ms"].append((now - t) * 1e3)
    p, q = m.pose.position, m.pose.orientation
    out.write(json.dumps({"stamp_ns": m.header.stamp.to_nsec(), "frame_id": m.header.frame_id,
                          "p": [p.x, p.y, p.z], "q_xyzw": [q.x, q.y, q.z, q.w]}) + "\n")
    out.flush()
    counts["grasps"] += 1


def on_markers(m):
    counts["markers"] += 1


def on_diag(m):
    counts["diagnostics"] += 1
    counts["diagnostic_stages"] = max(counts["diagnostic_stages"], len(m.status))


def stop(*_):
    out.close()
    with open(out_path + ".counts", "w") as f:
        json.dump(counts, f)
    sys.exit(0)


signal.signal(signal.SIGTERM, stop)
signal.signal(signal.SIGINT, stop)
rospy.init_node("grasp_listener", disable_signals=True)
sub = rospy.Subscriber(node + "/grasp", PoseStamped, on_grasp, queue_size=1000)
rospy.Subscriber(node + "/markers", MarkerArray, on_markers, queue_size=1000)
rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=100)
if len(sys.argv) > 3:
    from sensor_msgs.msg import Image
    rospy.Subscriber(sys.argv[3], Image, on_rgb, queue_size=1000)
while sub.get_num_connections() == 0:
    time.sleep(0.05)
open(out_path + ".ready", "w").close()
while True:
    time.sleep(0.1)
