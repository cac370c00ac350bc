#!/usr/bin/env python3
"""closeup's flow on a real rectified stereo pair with disparity ground truth, beside OpenCV's
DIS-medium, scored the way issue 3 scores held-back real pairs: AEPE on the non-occluded pixels.

    stereo_vs_dis.py LEFT RIGHT DISPARITY [closeup flow options ...]

LEFT and RIGHT are images of the same size; DISPARITY is the left image's disparity in pixels,
as a Middlebury PFM (`disp0.pfm`, inf = unknown), a 16-bit KITTI PNG (value / 256, 0 = unknown)
or an `.npz` / `.npy` array (non-finite = unknown). The true flow from left to right is
(−d, 0). A pixel counts as non-occluded when its target lies inside the right image and no
pixel with a larger disparity lands within one pixel of it (a z-buffer along each row of the
ground truth). Options after the three paths go to `closeup flow` unchanged, for example
`--flow-max-work-pixels 0`. Prints one line per method; no data is bundled (Middlebury's and
KITTI's pairs have their own terms). Needs `pip install opencv-python-headless numpy` and
`cargo build --release`.
"""
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLOSEUP = os.path.join(ROOT, "target", "release", "closeup")


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        if kind not in (b"Pf", b"PF"):
            sys.exit(f"'{path}': not a PFM file")
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.fromfile(f, "<f4" if scale < 0 else ">f4")
    channels = 3 if kind == b"PF" else 1
    if data.size != w * h * channels:
        sys.exit(f"'{path}': {data.size} values for {w}x{h}x{channels}")
    # PFM rows run bottom to top.
    return np.flipud(data.reshape(h, w, channels)[..., 0]).astype(np.float32)


def read_disparity(path):
    ext = os.path.splitext(path)[1].lower()
    if ext == ".pfm":
        d = read_pfm(path)
    elif ext == ".png":
        raw = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        if raw is None or raw.dtype != np.uint16:
            sys.exit(f"'{path}': expected a 16-bit PNG (KITTI disparity)")
        d = raw.astype(np.float32) / 256.0
        d[raw == 0] = np.inf
    elif ext == ".npz":
        with np.load(path) as z:
            d = z[z.files[0]].astype(np.float32)
    elif ext == ".npy":
        d = np.load(path).astype(np.float32)
    else:
        sys.exit(f"'{path}': unknown disparity format (pfm, png, npz, npy)")
    d = d.copy()
    d[~np.isfinite(d)] = np.nan
    return d


def non_occluded(disp):
    """Pixels whose target x − d is inside the image and not covered by a nearer pixel."""
    h, w = disp.shape
    valid = np.isfinite(disp)
    xs = np.arange(w, dtype=np.float32)[None, :]
    target = np.round(xs - np.where(valid, disp, 0.0)).astype(np.int64)
    inside = valid & (target >= 0) & (target < w)
    rows = np.broadcast_to(np.arange(h)[:, None], (h, w))
    flat = (rows * w + np.clip(target, 0, w - 1))[inside]
    nearest = np.full(h * w, -np.inf)
    np.maximum.at(nearest, flat, disp[inside])
    keep = np.zeros((h, w), bool)
    keep[inside] = disp[inside] >= nearest[flat] - 1.0
    return valid, keep


def read_flo(path):
    data = np.fromfile(path, np.float32)
    w, h = data[1:3].view(np.int32)
    return data[3:].reshape(h, w, 2)


def scores(flow, truth, valid, keep):
    err = np.sqrt(((flow - truth) ** 2).sum(-1))
    return err[keep].mean(), err[valid].mean(), 100.0 * (err[keep] > 3.0).mean()


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    left_path, right_path, disp_path = sys.argv[1:4]
    extra = sys.argv[4:]
    left = cv2.imread(left_path, cv2.IMREAD_COLOR)
    right = cv2.imread(right_path, cv2.IMREAD_COLOR)
    for path, img in ((left_path, left), (right_path, right)):
        if img is None:
            sys.exit(f"cannot read '{path}'")
    disp = read_disparity(disp_path)
    if left.shape != right.shape or left.shape[:2] != disp.shape:
        sys.exit(f"sizes differ: left {left.shape[:2]}, right {right.shape[:2]}, disparity {disp.shape}")
    valid, keep = non_occluded(disp)
    truth = np.dstack([-np.nan_to_num(disp), np.zeros_like(disp)])
    h, w = disp.shape
    print(f"{w}x{h}: {valid.mean() * 100:.1f} % of pixels with ground truth, "
          f"{keep.mean() * 100:.1f} % non-occluded; disparity {np.nanmin(disp):.1f} to {np.nanmax(disp):.1f} px")
    print(f"{'method':44s} {'AEPE non-occl.':>14s} {'AEPE all':>9s} {'>3 px':>7s} {'time':>8s}")

    engine = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    gl, gr = cv2.cvtColor(left, cv2.COLOR_BGR2GRAY), cv2.cvtColor(right, cv2.COLOR_BGR2GRAY)
    engine.calc(gl, gr, None)
    start = time.perf_counter()
    dis = engine.calc(gl, gr, None)
    dis_s = time.perf_counter() - start
    a, b, c = scores(dis, truth, valid, keep)
    print(f"{'DIS-medium (one direction)':44s} {a:14.3f} {b:9.3f} {c:6.1f}% {dis_s * 1000:6.0f}ms")

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "lr.flo")
        start = time.perf_counter()
        subprocess.run([CLOSEUP, "--quiet", "flow", left_path, right_path, "-o", out] + extra, check=True)
        ours_s = time.perf_counter() - start
        a, b, c = scores(read_flo(out), truth, valid, keep)
    print(f"{'closeup (both directions, process wall)':44s} {a:14.3f} {b:9.3f} {c:6.1f}% {ours_s * 1000:6.0f}ms")
    if extra:
        print(f"  closeup flow options: {' '.join(extra)}")


if __name__ == "__main__":
    main()
