#!/usr/bin/env python3
"""Interpolation speed: closeup's full pipeline beside OpenCV's classical baseline, in one run.

The baseline is DIS optical flow (preset MEDIUM) both ways plus a backward warp of both inputs
to t = 0.5 and a blend: what a user would otherwise run. Both sides see the same pair, scaled to
the same size, with warm-up runs first; wall time per interpolated frame is compared.

    pip install opencv-python-headless numpy
    cargo build --release
    python3 scripts/bench_vs_dis.py --size 1280x720 --frames 20

Any other argument goes to `closeup bench` as it is, so a job's own pipeline flags can be timed,
e.g. `python3 scripts/bench_vs_dis.py --flow-max-work-pixels 80000`.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def dis_interpolate(dis, a, b, ga, gb, t, grid):
    f01 = dis.calc(ga, gb, None)
    f10 = dis.calc(gb, ga, None)
    # Linear flow approximation: the pixel at p in frame t came from p + t*F10(p) in A and from
    # p + (1-t)*F01(p) in B.
    ma = grid + t * f10
    mb = grid + (1.0 - t) * f01
    wa = cv2.remap(a, ma[..., 0], ma[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    wb = cv2.remap(b, mb[..., 0], mb[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return cv2.addWeighted(wa, 1.0 - t, wb, t, 0.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--closeup", default=os.path.join(ROOT, "target", "release", "closeup"))
    ap.add_argument("--a", default=os.path.join(ROOT, "assets", "bbb", "frame_050.png"))
    ap.add_argument("--b", default=os.path.join(ROOT, "assets", "bbb", "frame_052.png"))
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--resample", default="cubic", choices=["cubic", "splat"],
                    help="closeup's resampling of the views (closeup bench --resample)")
    args, closeup_flags = ap.parse_known_args()
    w, h = (int(v) for v in args.size.lower().split("x"))

    a = cv2.resize(cv2.imread(args.a, cv2.IMREAD_COLOR), (w, h), interpolation=cv2.INTER_AREA)
    b = cv2.resize(cv2.imread(args.b, cv2.IMREAD_COLOR), (w, h), interpolation=cv2.INTER_AREA)
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    grid = np.dstack(np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32)))
    for _ in range(args.warmup):
        dis_interpolate(dis, a, b, cv2.cvtColor(a, cv2.COLOR_BGR2GRAY), cv2.cvtColor(b, cv2.COLOR_BGR2GRAY), 0.5, grid)
    start = time.perf_counter()
    for _ in range(args.frames):
        # Grey conversion is part of the baseline's per-frame work, as upload is part of ours.
        ga = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY)
        gb = cv2.cvtColor(b, cv2.COLOR_BGR2GRAY)
        dis_interpolate(dis, a, b, ga, gb, 0.5, grid)
    dis_ms = (time.perf_counter() - start) * 1000.0 / args.frames

    start = time.perf_counter()
    f = None
    for _ in range(args.frames):
        f = dis.calc(cv2.cvtColor(a, cv2.COLOR_BGR2GRAY), cv2.cvtColor(b, cv2.COLOR_BGR2GRAY), None)
    dis_one_direction_ms = (time.perf_counter() - start) * 1000.0 / args.frames
    del f

    cmd = [args.closeup, "bench", "--size", f"{w}x{h}", "--frames", str(args.frames), "--json", "--quiet",
           "--resample", args.resample] + closeup_flags
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    ours = json.loads(out)
    result = {
        "size": f"{w}x{h}",
        "frames": args.frames,
        "opencv_threads": cv2.getNumThreads(),
        "dis_medium_interpolate_ms_per_frame": round(dis_ms, 2),
        "dis_medium_one_direction_ms": round(dis_one_direction_ms, 2),
        "closeup_wall_ms_per_frame": ours["wall_ms_per_frame"],
        "closeup_gpu_ms_per_frame": ours.get("gpu_ms_per_frame"),
        "closeup_flow_gpu_ms": ours.get("flow_gpu_ms"),
        "ratio_wall_vs_dis": round(ours["wall_ms_per_frame"] / dis_ms, 3),
        "adapter": ours["adapter"],
        "closeup_flags": closeup_flags,
        "passes": ours["passes"],
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"size {w}x{h}, {args.frames} frames, adapter {ours['adapter']}")
        if closeup_flags:
            print(f"closeup flags: {' '.join(closeup_flags)}")
        print(f"DIS-medium + backward warp:  {dis_ms:8.2f} ms/frame (DIS one direction {dis_one_direction_ms:.2f} ms)")
        print(f"closeup (wall, with I/O):    {ours['wall_ms_per_frame']:8.2f} ms/frame  -> ratio {result['ratio_wall_vs_dis']:.2f}x")
        if ours.get("gpu_ms_per_frame") is not None:
            print(f"closeup GPU time:            {ours['gpu_ms_per_frame']:8.2f} ms/frame")
        for p in ours["passes"]:
            print(f"  {p['name']:<28} {p['gpu_ms']:8.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
