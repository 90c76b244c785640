#!/usr/bin/python3
"""Writes the bad-bag corpus and a bag of every supported encoding with ROS's own Python rosbag writer
(an independent implementation of the format, not graspflow's BagWriter) into the folder given.

Each bag holds 3 colour and 3 depth images of 8x6 px at stamps 1.1, 1.2, 1.3 s (depth 5 ms later), a
CameraInfo with each colour image and /tf world -> camera_rgb_optical_frame at 1.0 ... 1.4 s, unless the
case says otherwise:
  good.bag                 rgb8 + 32FC1, nothing wrong
  wrong_encoding.bag       colour message 1 is yuv422, depth message 2 is 8UC1
  size_mismatch.bag        colour message 0 is one row short of height x step, depth message 1 is 4x3 px
                           (the CameraInfo says 8x6)
  missing_camera_info.bag  no CameraInfo at all
  truncated.bag            good.bag cut in the middle
  unindexed.bag            good.bag with index_pos 0 in its file header, as a recording that was never
                           closed leaves it (rosbag record killed)
  encodings.bag            bgr8, mono8 and rgb8 colour; 16UC1 (mm) and 32FC1 depth; the TUM bags' tf
                           chain: /world -> /kinect on /tf at 10 Hz, /kinect -> /openni_rgb_optical_frame on
                           /tf_static, images in /openni_rgb_optical_frame
Run with /usr/bin/python3 (Debian's rosbag module).
"""
import struct
import sys

import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage

W, H = 8, 6
OPTICAL = "camera_rgb_optical_frame"


def stamp(t):
    return rospy.Time.from_sec(t)


def image(t, enc, frame, w=W, h=H, fill=None):
    m = Image()
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    m.width, m.height, m.encoding = w, h, enc
    bpp = {"rgb8": 3, "bgr8": 3, "mono8": 1, "yuv422": 2, "8UC1": 1, "16UC1": 2, "32FC1": 4}[enc]
    m.step = w * bpp
    if fill is None:
        m.data = bytes((i * 7) % 251 for i in range(m.step * h))
    else:
        m.data = fill(w, h)
    return m


def depth32(w, h, metres=1.25):
    return struct.pack("<%df" % (w * h), *([metres] * (w * h)))


def info(t, frame, w=W, h=H):
    m = CameraInfo()
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    m.width, m.height = w, h
    m.K = [10.0, 0, 3.5, 0, 11.0, 2.5, 0, 0, 1]
    return m


def tf(t, parent, child, x, y=0.0, z=1.0, q=(0.0, 0.0, 0.0, 1.0)):
    ts = TransformStamped()
    ts.header.stamp = stamp(t)
    ts.header.frame_id = parent
    ts.child_frame_id = child
    ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = x, y, z
    (ts.transform.rotation.x, ts.transform.rotation.y, ts.transform.rotation.z,
     ts.transform.rotation.w) = q
    return TFMessage(transforms=[ts])


def write(path, rgb=None, depth=None, with_info=True, extra=None):
    """rgb(k, t) / depth(k, t) -> Image messages; the default ones are good."""
    rgb = rgb or (lambda k, t: image(t, "rgb8", OPTICAL))
    depth = depth or (lambda k, t: image(t, "32FC1", OPTICAL, fill=depth32))
    with rosbag.Bag(path, "w") as bag:
        for k in range(5):
            t = 1.0 + 0.1 * k
            bag.write("/tf", tf(t, "world", OPTICAL, x=t), stamp(t))
        for k in range(3):
            t = 1.1 + 0.1 * k
            if with_info:
                bag.write("/camera/rgb/camera_info", info(t, OPTICAL), stamp(t))
            bag.write("/camera/rgb/image_color", rgb(k, t), stamp(t))
            bag.write("/camera/depth/image", depth(k, t + 0.005), stamp(t + 0.005))
        if extra:
            extra(bag)


def main(out):
    write(out + "/good.bag")
    write(out + "/wrong_encoding.bag",
          rgb=lambda k, t: image(t, "yuv422" if k == 1 else "rgb8", OPTICAL),
          depth=lambda k, t: image(t, "8UC1", OPTICAL) if k == 2 else image(t, "32FC1", OPTICAL,
                                                                                fill=depth32))

    def short_rgb(k, t):
        m = image(t, "rgb8", OPTICAL)
        if k == 0:
            m.data = m.data[: -m.step]
        return m

    write(out + "/size_mismatch.bag", rgb=short_rgb,
          depth=lambda k, t: image(t, "32FC1", OPTICAL, w=4, h=3, fill=depth32) if k == 1
          else image(t, "32FC1", OPTICAL, fill=depth32))
    write(out + "/missing_camera_info.bag", with_info=False)

    good = open(out + "/good.bag", "rb").read()
    open(out + "/truncated.bag", "wb").write(good[: len(good) // 2])
    d = bytearray(good)
    i = d.find(b"index_pos=")
    d[i + 10:i + 18] = struct.pack("<Q", 0)
    open(out + "/unindexed.bag", "wb").write(bytes(d))

    # Encodings and the TUM bags' tf chain.
    frame = "/openni_rgb_optical_frame"
    rgb_enc = ["bgr8", "mono8", "rgb8"]
    mm = lambda w, h: struct.pack("<%dH" % (w * h), *([1250] * (w * h)))
    with rosbag.Bag(out + "/encodings.bag", "w") as bag:
        st = tf(0.5, "/kinect", frame, x=0.0, y=0.5, z=0.0)
        bag.write("/tf_static", st, stamp(0.5))
        for k in range(5):
            t = 1.0 + 0.1 * k
            bag.write("/tf", tf(t, "/world", "/kinect", x=10.0 * k), stamp(t))
        for k in range(3):
            t = 1.15 + 0.1 * k  # halfway between two /tf stamps: x = 10 k + 5
            bag.write("/camera/rgb/camera_info", info(t, frame), stamp(t))
            bag.write("/camera/rgb/image_color", image(t, rgb_enc[k], frame), stamp(t))
            if k == 1:
                d = image(t, "16UC1", frame, fill=mm)
            else:
                d = image(t, "32FC1", frame, fill=depth32)
            bag.write("/camera/depth/image", d, stamp(t))


if __name__ == "__main__":
    main(sys.argv[1])
