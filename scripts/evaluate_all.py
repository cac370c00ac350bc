#!/usr/bin/env python3
"""The project's scores on all six scenes beside OpenCV's DIS-medium baselines, in one table.

For each scene: `closeup scene NAME -o DIR`, `closeup eval DIR --json` (flow AEPE, views, close-ups),
DIS-medium flow both ways scored on the same non-occluded pixels, and the DIS interpolation baseline
(both inputs backward-warped to t and blended). Then the real pair: Big Buck Bunny 050 + 052 against
051. Prints a Markdown table and writes everything as JSON.

    pip install opencv-python-headless numpy
    cargo build --release
    python3 scripts/evaluate_all.py [--size 640x480] [--out DIR]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = ["layers", "floor", "thin", "flat", "exposure", "moving"]


def read_flo(path):
    with open(path, "rb") as f:
        data = np.fromfile(f, np.float32)
    w, h = data[1:3].view(np.int32)
    return data[3:].reshape(h, w, 2)


def read_rgb(path):
    return cv2.imread(path, cv2.IMREAD_COLOR)


def dis_flows(a, b):
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    ga, gb = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY), cv2.cvtColor(b, cv2.COLOR_BGR2GRAY)
    return dis.calc(ga, gb, None), dis.calc(gb, ga, None)


def aepe(est, gt, occ):
    valid = occ < 128
    err = np.sqrt(((est - gt) ** 2).sum(-1))[valid]
    return float(err.mean()), float((err > 3.0).mean())


def psnr(x, y):
    mse = np.mean((x.astype(np.float64) - y.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def dis_interpolate(a, b, f01, f10, t):
    h, w = a.shape[:2]
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    wa = cv2.remap(a, xs + t * f10[..., 0], ys + t * f10[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    wb = cv2.remap(b, xs + (1 - t) * f01[..., 0], ys + (1 - t) * f01[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    out = (1 - t) * wa.astype(np.float32) + t * wb.astype(np.float32)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def mean_of(rows, task, method, key):
    vals = [r[key] for r in rows if r["task"] == task and r["method"] == method and r.get(key) is not None]
    return float(np.mean(vals)) if vals else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    closeup = os.path.join(ROOT, "target", "release", "closeup")
    out = args.out or tempfile.mkdtemp(prefix="closeup_eval_")
    os.makedirs(out, exist_ok=True)
    results = {}
    for name in SCENES:
        d = os.path.join(out, name)
        subprocess.run([closeup, "scene", name, "-o", d, "--size", args.size, "--quiet"], check=True)
        ev = json.loads(subprocess.run([closeup, "eval", d, "--json", "--quiet"], check=True,
                                       capture_output=True, text=True).stdout)
        rows = ev["rows"]
        meta = json.load(open(os.path.join(d, "scene.json")))
        views = {v["t"]: os.path.join(d, v["file"]) for v in meta["views"]}
        a, b = read_rgb(views[0.0]), read_rgb(views[1.0])
        f01, f10 = dis_flows(a, b)
        gt01, gt10 = read_flo(os.path.join(d, "flow_01.flo")), read_flo(os.path.join(d, "flow_10.flo"))
        occ01 = cv2.imread(os.path.join(d, "occ_01.png"), cv2.IMREAD_GRAYSCALE)
        occ10 = cv2.imread(os.path.join(d, "occ_10.png"), cv2.IMREAD_GRAYSCALE)
        dis01, dis10 = aepe(f01, gt01, occ01), aepe(f10, gt10, occ10)
        dis_views = [psnr(dis_interpolate(a, b, f01, f10, t), read_rgb(views[t])) for t in (0.25, 0.5, 0.75)]
        ours01 = [r for r in rows if r["task"] == "flow" and r["method"] == "closeup" and r["direction"] == "01"][0]
        ours10 = [r for r in rows if r["task"] == "flow" and r["method"] == "closeup" and r["direction"] == "10"][0]
        results[name] = {
            "flow_aepe_01": ours01["aepe"], "flow_aepe_10": ours10["aepe"],
            "dis_aepe_01": dis01[0], "dis_aepe_10": dis10[0],
            "occlusion_precision_01": ours01.get("occlusion_precision"),
            "occlusion_recall_01": ours01.get("occlusion_recall"),
            "views_psnr": mean_of(rows, "view", "closeup", "psnr"),
            "views_psnr_true_flow": mean_of(rows, "view", "closeup (true flow)", "psnr"),
            "views_psnr_dis_baseline": float(np.mean(dis_views)),
            "views_psnr_cross_fade": mean_of(rows, "view", "cross-fade", "psnr"),
            "zoom_psnr": mean_of(rows, "zoom", "closeup zoom", "psnr"),
            "zoom_psnr_true_flow": mean_of(rows, "zoom", "closeup zoom (true flow)", "psnr"),
            "zoom_psnr_simple": mean_of(rows, "zoom", "simple magnification", "psnr"),
        }
        print(f"{name}: done", file=sys.stderr)

    bbb = os.path.join(ROOT, "assets", "bbb")
    a, b, t = (read_rgb(os.path.join(bbb, f"frame_05{i}.png")) for i in (0, 2, 1))
    mid = os.path.join(out, "bbb_{t}.png")
    subprocess.run([closeup, "interpolate", os.path.join(bbb, "frame_050.png"), os.path.join(bbb, "frame_052.png"),
                    "-t", "0.5", "-o", mid, "--quiet"], check=True)
    f01, f10 = dis_flows(a, b)
    results["bbb_050_052_vs_051"] = {
        "closeup_psnr": psnr(read_rgb(mid.replace("{t}", "0.5")), t),
        "dis_baseline_psnr": psnr(dis_interpolate(a, b, f01, f10, 0.5), t),
    }
    with open(os.path.join(out, "evaluate_all.json"), "w") as f:
        json.dump(results, f, indent=2)

    print(f"| scene | AEPE 01 / 10 | DIS AEPE 01 / 10 | views dB | true-flow views | DIS views | zoom dB | true-flow zoom | simple zoom |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in SCENES:
        r = results[name]
        print(f"| {name} | {r['flow_aepe_01']:.3f} / {r['flow_aepe_10']:.3f} | {r['dis_aepe_01']:.3f} / {r['dis_aepe_10']:.3f} | "
              f"{r['views_psnr']:.2f} | {r['views_psnr_true_flow']:.2f} | {r['views_psnr_dis_baseline']:.2f} | "
              f"{r['zoom_psnr']:.2f} | {r['zoom_psnr_true_flow']:.2f} | {r['zoom_psnr_simple']:.2f} |")
    r = results["bbb_050_052_vs_051"]
    print(f"\nBig Buck Bunny 050+052 vs 051: closeup {r['closeup_psnr']:.2f} dB, DIS baseline {r['dis_baseline_psnr']:.2f} dB")
    print(f"(all figures in {out}/evaluate_all.json)")


if __name__ == "__main__":
    main()
