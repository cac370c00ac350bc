#!/usr/bin/env python3
"""OpenCV DIS optical flow (preset MEDIUM) on an image pair, both directions, as the baseline
closeup's LK flow is compared against.

    dis_flow.py SCENE_DIR            # reads view_0.png / view_1.png (or view_0.00.png ...)
    dis_flow.py A.png B.png [OUTDIR]

Writes dis_01.flo and dis_10.flo (Middlebury) next to the inputs (or in OUTDIR) and prints the
median time of one direction over several runs (the first, warm-up run excluded).
Needs `pip install opencv-python-headless numpy`.
"""
import glob
import os
import sys
import time

import cv2
import numpy as np


def write_flo(path, flow):
    h, w = flow.shape[:2]
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        np.array([202021.25], np.float32).tofile(f)
        np.array([w, h], np.int32).tofile(f)
        flow.astype(np.float32).tofile(f)
    os.replace(tmp, path)


def find_view(folder, t):
    for pattern in (f"view_{t}.png", f"view_{t}.00.png", f"view_{t}.0.png", f"view_{t}*.png"):
        hits = sorted(glob.glob(os.path.join(folder, pattern)))
        if hits:
            return hits[0]
    sys.exit(f"{folder}: no view_{t}*.png")


def grey(path):
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        sys.exit(f"cannot read '{path}'")
    return img


def main():
    args = sys.argv[1:]
    if len(args) == 1 and os.path.isdir(args[0]):
        a_path, b_path, out = find_view(args[0], 0), find_view(args[0], 1), args[0]
    elif len(args) in (2, 3):
        a_path, b_path = args[0], args[1]
        out = args[2] if len(args) == 3 else os.path.dirname(os.path.abspath(a_path))
    else:
        sys.exit(__doc__)
    a, b = grey(a_path), grey(b_path)
    if a.shape != b.shape:
        sys.exit(f"'{a_path}' and '{b_path}' differ in size")
    runs = int(os.environ.get("DIS_RUNS", "5"))
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    dis.calc(a, b, None)  # warm-up
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        f01 = dis.calc(a, b, None)
        times.append((time.perf_counter() - t) * 1e3)
    f10 = dis.calc(b, a, None)
    write_flo(os.path.join(out, "dis_01.flo"), f01)
    write_flo(os.path.join(out, "dis_10.flo"), f10)
    times.sort()
    h, w = a.shape
    print(f"DIS medium {w}x{h}, one direction: median {times[len(times) // 2]:.1f} ms "
          f"(min {times[0]:.1f}) over {runs} runs, {cv2.getNumThreads()} threads")


if __name__ == "__main__":
    main()
