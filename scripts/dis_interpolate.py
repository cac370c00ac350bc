#!/usr/bin/env python3
"""The classical interpolation baseline closeup's views are compared against: OpenCV DIS flow
(preset MEDIUM) both ways, both inputs backward-warped to t, blended with weights 1 - t and t.

    dis_interpolate.py SCENE_DIR [-o 'OUT_{t}.png']           # t = 0.25, 0.5, 0.75 of a scene
    dis_interpolate.py A.png B.png -t 0.5 [--truth T.png] [-o 'OUT_{t}.png']

Backward warping needs the flow from the view at t to A and B, which DIS does not give; the
usual linear approximation is used, sampled at the target pixel p itself:
    F_t->0(p) ~= t * F_10(p),   F_t->1(p) ~= (1 - t) * F_01(p)
(exact for constant flow; wrong by the local flow variation near motion boundaries, and no
occlusion reasoning - which is what makes it a baseline). Prints PSNR (8-bit RGB, MAX 255, as
closeup's eval) against the ground truth where one is given. Needs
`pip install opencv-python-headless numpy`.
"""
import argparse
import json
import os
import sys

import cv2
import numpy as np


def read(path):
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if img is None:
        sys.exit(f"cannot read '{path}'")
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if img.shape[2] == 4:
        img = img[:, :, :3]
    scale = 65535.0 if img.dtype == np.uint16 else 255.0
    return img.astype(np.float32) / scale


def dis(a, b):
    engine = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    ga = cv2.cvtColor((a * 255).round().astype(np.uint8), cv2.COLOR_BGR2GRAY)
    gb = cv2.cvtColor((b * 255).round().astype(np.uint8), cv2.COLOR_BGR2GRAY)
    return engine.calc(ga, gb, None), engine.calc(gb, ga, None)


def warp(img, flow):
    h, w = flow.shape[:2]
    # remap samples at pixel indices; flow is a displacement of pixel centres, so the same
    # displacement applies to indices.
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    return cv2.remap(img, xs + flow[..., 0], ys + flow[..., 1], cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE)


def interpolate(a, b, f01, f10, t):
    w0, w1 = 1.0 - t, t
    return w0 * warp(a, t * f10) + w1 * warp(b, (1.0 - t) * f01)


def psnr(x, y):
    qx = np.clip(np.round(x * 255), 0, 255).astype(np.int64)
    qy = np.clip(np.round(y * 255), 0, 255).astype(np.int64)
    mse = np.mean((qx - qy) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("inputs", nargs="+", help="SCENE_DIR, or A B")
    p.add_argument("-t", default=None, help="comma-separated t (default 0.25,0.5,0.75)")
    p.add_argument("--truth", default=None, help="comma-separated ground-truth files, one per t")
    p.add_argument("-o", "--output", default=None, help="output path with {t}")
    args = p.parse_args()
    truths = {}
    if len(args.inputs) == 1:
        folder = args.inputs[0]
        with open(os.path.join(folder, "scene.json")) as f:
            meta = json.load(f)
        views = {v["t"]: os.path.join(folder, v["file"]) for v in meta["views"]}
        a, b = read(views[0.0]), read(views[1.0])
        ts = [float(t) for t in args.t.split(",")] if args.t else [0.25, 0.5, 0.75]
        truths = {t: views[t] for t in ts if t in views}
    elif len(args.inputs) == 2:
        a, b = read(args.inputs[0]), read(args.inputs[1])
        ts = [float(t) for t in args.t.split(",")] if args.t else [0.5]
        if args.truth:
            files = args.truth.split(",")
            if len(files) != len(ts):
                sys.exit("--truth needs one file per t")
            truths = dict(zip(ts, files))
    else:
        sys.exit("give SCENE_DIR or A B")
    if a.shape != b.shape:
        sys.exit("the images differ in size")
    f01, f10 = dis(a, b)
    scores = []
    for t in ts:
        out = interpolate(a, b, f01, f10, t)
        if args.output:
            name = args.output.replace("{t}", f"{t:g}")
            cv2.imwrite(name, np.clip(np.round(out * 255), 0, 255).astype(np.uint8))
        if t in truths:
            s = psnr(out, read(truths[t]))
            scores.append(s)
            print(f"t={t:g} PSNR {s:.2f} dB")
    if scores:
        print(f"mean PSNR {np.mean(scores):.2f} dB")


if __name__ == "__main__":
    main()
