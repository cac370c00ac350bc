#!/usr/bin/env python3
"""Sequence mode on a real clip against the classical baseline (issue 7's check).

Decodes the clip (default: the Big Buck Bunny clip beside the repository), keeps the even
frames only, runs `closeup sequence EVEN -o OUT --factor 2`, and compares each interpolated
frame with the original odd frame it replaces. The baseline interpolates the same pairs with
OpenCV DIS-medium flow both ways, backward-warps both frames to t = 0.5 and blends them.

    pip install opencv-python-headless numpy    # ffmpeg on PATH
    cargo build --release
    python3 scripts/sequence_vs_dis.py [CLIP.mp4]
"""
import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_CLIP = os.path.join(ROOT, "..", "shared", "data", "bbb", "clip_50_65.mp4")


def psnr(x, y):
    mse = np.mean((x.astype(np.float64) - y.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def dis_midpoint(a, b, dis):
    ga, gb = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY), cv2.cvtColor(b, cv2.COLOR_BGR2GRAY)
    f01, f10 = dis.calc(ga, gb, None), dis.calc(gb, ga, None)
    h, w = ga.shape
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    t = 0.5
    wa = cv2.remap(a, xs + t * f10[..., 0], ys + t * f10[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    wb = cv2.remap(b, xs + (1 - t) * f01[..., 0], ys + (1 - t) * f01[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    out = (1 - t) * wa.astype(np.float32) + t * wb.astype(np.float32)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def main():
    clip = sys.argv[1] if len(sys.argv) > 1 else DEFAULT_CLIP
    closeup = os.path.join(ROOT, "target", "release", "closeup")
    work = tempfile.mkdtemp(prefix="closeup_seq_")
    try:
        frames_dir, even_dir, out_dir = (os.path.join(work, d) for d in ("all", "even", "out"))
        os.makedirs(frames_dir)
        os.makedirs(even_dir)
        # Passthrough timing: never duplicate or drop frames.
        subprocess.run(["ffmpeg", "-v", "error", "-i", clip, "-vsync", "0",
                        os.path.join(frames_dir, "f_%04d.png")], check=True)
        frames = sorted(glob.glob(os.path.join(frames_dir, "f_*.png")))
        for i in range(0, len(frames), 2):
            shutil.copy(frames[i], os.path.join(even_dir, os.path.basename(frames[i])))
        started = time.perf_counter()
        subprocess.run([closeup, "sequence", even_dir, "-o", out_dir, "--factor", "2", "--quiet"], check=True)
        ours_seconds = time.perf_counter() - started
        outs = sorted(glob.glob(os.path.join(out_dir, "frame_*.png")))
        evens = len(range(0, len(frames), 2))
        assert len(outs) == 2 * (evens - 1) + 1, (len(outs), evens)
        dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
        ours, base = [], []
        dis_seconds = 0.0
        for k in range(evens - 1):
            truth = cv2.imread(frames[2 * k + 1])
            ours.append(psnr(cv2.imread(outs[2 * k + 1]), truth))
            a, b = cv2.imread(frames[2 * k]), cv2.imread(frames[2 * k + 2])
            t0 = time.perf_counter()
            mid = dis_midpoint(a, b, dis)
            dis_seconds += time.perf_counter() - t0
            base.append(psnr(mid, truth))
        result = {
            "clip": os.path.abspath(clip),
            "input_frames": evens,
            "output_frames": len(outs),
            "closeup_mean_psnr": round(float(np.mean(ours)), 3),
            "dis_mean_psnr": round(float(np.mean(base)), 3),
            "closeup_psnr": [round(v, 2) for v in ours],
            "dis_psnr": [round(v, 2) for v in base],
            "closeup_seconds": round(ours_seconds, 2),
            "dis_seconds": round(dis_seconds, 2),
        }
        print(json.dumps(result, indent=2))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
