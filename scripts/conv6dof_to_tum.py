#!/usr/bin/python3
# Converts one NVlabs/6dof-graspnet demo/data/*.npy frame into graspflow's TUM layout
# (rgb/, depth/ uint16 mm, rgb.txt, depth.txt, camera.json); used for tests/data/nv6dof_*.
#   conv6dof.py <file.npy> <name> <out dir>   (run with /usr/bin/python3: numpy + PIL)
import numpy as np, json, hashlib, os, sys
from PIL import Image
src, name, out = sys.argv[1], sys.argv[2], sys.argv[3]
raw = open(src, 'rb').read()
d = np.load(src, allow_pickle=True, encoding='latin1').item()
K = np.asarray(d['intrinsics_matrix'], float)
rgb = np.asarray(d['image']).astype(np.uint8)
z = np.asarray(d['depth'], np.float64)
mm = np.where(np.isfinite(z) & (z > 0), np.round(z * 1000.0), 0)
assert mm.max() < 65535
h, w = z.shape
assert rgb.shape == (h, w, 3)
os.makedirs(out + '/rgb', exist_ok=True); os.makedirs(out + '/depth', exist_ok=True)
t = '0.000000'
Image.fromarray(rgb, 'RGB').save(f'{out}/rgb/{t}.png')
Image.fromarray(mm.astype(np.uint16)).save(f'{out}/depth/{t}.png')
open(out + '/rgb.txt', 'w').write(f"# color images\n# file: '{name}'\n# timestamp filename\n{t} rgb/{t}.png\n")
open(out + '/depth.txt', 'w').write(f"# depth maps\n# file: '{name}'\n# timestamp filename\n{t} depth/{t}.png\n")
cam = {"width": w, "height": h, "fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2], "depth_scale": 1000.0}
open(out + '/camera.json', 'w').write(json.dumps(cam, indent=2) + '\n')
valid = mm > 0
print(json.dumps({"sha256": hashlib.sha256(raw).hexdigest(), "bytes": len(raw), "K": K.tolist(),
                  "depth_valid_frac": round(float(valid.mean()), 4),
                  "depth_mm_min_max": [int(mm[valid].min()), int(mm[valid].max())],
                  "smoothed_object_pc_points": int(np.asarray(d['smoothed_object_pc']).shape[0])}))
