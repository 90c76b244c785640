#!/usr/bin/python3
"""wait_decided.py NODE IMAGES TIMEOUT_S: waits until the /diagnostics of node NODE (e.g. /graspflow)
report at least IMAGES images received and none still waiting for its CameraInfo or pose, that is until
the node has decided every image a finished `rosbag play` sent it. Exit 0 then; exit 1 after TIMEOUT_S
seconds, printing the last figures seen (an image lost before it reached the node never arrives)."""
import sys
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray

node, want, timeout = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
last = {}


def on_diag(m):
    for st in m.status:
        if st.name == node:
            last.update({kv.key: kv.value for kv in st.values})


rospy.init_node("wait_decided", anonymous=True, disable_signals=True)
rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=10)
until = time.monotonic() + timeout
while time.monotonic() < until:
    if int(last.get("images received", 0)) >= want and int(last.get("images waiting", 1)) == 0:
        print(f"{node}: {last['images received']} images received, none waiting")
        sys.exit(0)
    time.sleep(0.05)
print(f"{node}: after {timeout:.0f} s, {last.get('images received', 'no')} of {want} images received, "
      f"{last.get('images waiting', '?')} waiting")
sys.exit(1)
