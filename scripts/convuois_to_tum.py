#!/usr/bin/python3
# Converts one chrisdxie/uois example_images/image_*.npy frame into graspflow's TUM layout
# (rgb/, depth/ uint16 mm, rgb.txt, depth.txt, camera.json); used for tests/data/uois_image_*.
#   convuois.py <file.npy> <name> <out dir>   (run with /usr/bin/python3: numpy + PIL)
"""Convert one UOIS example image (pickled dict: rgb uint8 HxWx3, depth uint16 mm) to a TUM folder."""
import numpy as np, json, hashlib, os, sys
from PIL import Image
src, params, name, out = sys.argv[1:5]
raw = open(src, 'rb').read()
d = np.load(src, allow_pickle=True, encoding='latin1').item()
p = json.load(open(params))
rgb = np.asarray(d['rgb']); z = np.asarray(d['depth'])
assert rgb.dtype == np.uint8 and z.dtype == np.uint16 and rgb.shape[:2] == z.shape
h, w = z.shape
assert (w, h) == (p['img_width'], p['img_height'])
os.makedirs(out + '/rgb', exist_ok=True); os.makedirs(out + '/depth', exist_ok=True)
t = '0.000000'
Image.fromarray(rgb, 'RGB').save(f'{out}/rgb/{t}.png')
Image.fromarray(z).save(f'{out}/depth/{t}.png')          # already millimetres, 0 = missing
open(out + '/rgb.txt', 'w').write(f"# color images\n# file: '{name}'\n# timestamp filename\n{t} rgb/{t}.png\n")
open(out + '/depth.txt', 'w').write(f"# depth maps\n# file: '{name}'\n# timestamp filename\n{t} depth/{t}.png\n")
cam = {"width": w, "height": h, "fx": p['fx'], "fy": p['fy'], "cx": p['x_offset'], "cy": p['y_offset'], "depth_scale": 1000.0}
open(out + '/camera.json', 'w').write(json.dumps(cam, indent=2) + '\n')
v = z > 0
print(json.dumps({"sha256": hashlib.sha256(raw).hexdigest(), "bytes": len(raw),
                  "params_sha256": hashlib.sha256(open(params, 'rb').read()).hexdigest(),
                  "depth_valid_frac": round(float(v.mean()), 4), "depth_mm_min_max": [int(z[v].min()), int(z[v].max())]}))
