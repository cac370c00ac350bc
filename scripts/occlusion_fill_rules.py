#!/usr/bin/env python3
"""Rules for the flow's occlusion fill, tried on the host: flows for VIEWS_FLO_DIR / ZOOM_FLO_DIR.

    VIEWS_NO_FILL=1 VIEWS_DUMP=PRE target/release/examples/views_eval SCENE_DIR... bbb
    python3 scripts/occlusion_fill_rules.py PRE OUT SCENE_DIR... [--pair bbb A.png B.png]
    VIEWS_FLO_DIR=OUT/RULE target/release/examples/views_eval SCENE_DIR... bbb
    ZOOM_FLO_DIR=OUT/RULE target/release/examples/zoom_eval [WxH] SCENE_DIR

PRE holds the pipeline's flows without the fill (`<name>_01.flo`, `<name>_10.flo`; a
`ZOOM_NO_OCC_FILL=1 ZOOM_DUMP=1` run of zoom_eval writes the same ones to target/zoom_eval).
For each scene this script redoes what shaders/flow_occlusion_fill.wgsl does: the
forward-backward check of both flows (fb threshold 1 px), the occluded pixels (check below 1/e,
match inside the image), and per occluded pixel the first clear pixel within the radius along
each of eight directions. Each rule then picks one of those (or of the first *reliable* pixels,
check >= 0.95) and the result goes to OUT/RULE/<name>_01.flo and _10.flo. Where the scene folder
has the true flow, it prints each rule's mean error on the pixels it fills (A->B / B->A).

Rules:
  colour         the pipeline's: the clear pixel of the nearest colour (sum of |dR|+|dG|+|dB|)
  reliable       the reliable pixel of the nearest colour, the colour rule where none is reliable
                 (the pipeline's depth fill, FlowParams::depth_fill, which the close-up uses)
  union_P        nearest colour among both sets, a clear pixel's distance counted P higher
  oracle_clear   the clear pixel nearest the true flow (needs the truth; the ceiling of a rule)
  oracle_reliable  the same among the reliable pixels

The colours are the scene's view_0.png and view_1.png (or the pair's images). The pipeline fills
from the images its colour correction gave the flow, so on a pair whose exposures differ (the
`exposure` scene, some real pairs) the colour rule here differs a little from the pipeline's;
on the other scenes it gives the pipeline's flows exactly. Compare rules with each other here.
"""
import argparse
import os
import sys

import numpy as np
from PIL import Image

# The same folder's .flo reader and writer.
from zoom_flow_ablation import read_flo, write_flo

# shaders/flow_occlusion_fill.wgsl's OCCLUDED_BELOW: exp(-1), an error above the threshold.
OCCLUDED_BELOW = float(np.exp(-1.0))
RELIABLE_FROM = 0.95
FB_THRESHOLD = 1.0
# The GPU's order of directions, whose first strict minimum wins a tie.
DIRECTIONS = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (1, -1), (-1, 1)]


def read_rgb(path):
    return np.asarray(Image.open(path).convert("RGB"), np.float32) / 255.0


def bilinear(field, x, y):
    """field sampled at pixel-centre coordinates (x, y), edges clamped, as the shaders do."""
    h, w = field.shape[:2]
    sx, sy = x - 0.5, y - 0.5
    x0, y0 = np.floor(sx), np.floor(sy)
    ax, ay = (sx - x0)[..., None], (sy - y0)[..., None]
    x0, y0 = x0.astype(int), y0.astype(int)

    def at(xx, yy):
        return field[np.clip(yy, 0, h - 1), np.clip(xx, 0, w - 1)]

    top = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * ax
    bottom = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * ax
    return top + (bottom - top) * ay


def check(flow, other):
    """Forward-backward agreement in [0, 1] (0 where the match leaves) and the occluded mask."""
    h, w = flow.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    qx, qy = xx + 0.5 + flow[..., 0], yy + 0.5 + flow[..., 1]
    inside = (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h)
    error = np.linalg.norm(flow + bilinear(other, qx, qy), axis=2)
    agreement = np.exp(-((error / FB_THRESHOLD) ** 2))
    agreement[~inside] = 0.0
    return agreement, (agreement < OCCLUDED_BELOW) & inside


def candidates(agreement, occluded):
    """Per occluded pixel and direction, the index of the first clear and of the first reliable
    pixel within the radius (-1 for none)."""
    h, w = occluded.shape
    radius = max(max(w, h) * 3 // 40, 4)
    ys, xs = np.nonzero(occluded)
    clear = -np.ones((8, len(ys)), int)
    reliable = -np.ones((8, len(ys)), int)
    flat_agreement, flat_occluded = agreement.ravel(), occluded.ravel()
    for d, (dx, dy) in enumerate(DIRECTIONS):
        for k in range(1, radius + 1):
            px, py = xs + dx * k, ys + dy * k
            inside = (px >= 0) & (py >= 0) & (px < w) & (py < h)
            j = np.where(inside, np.clip(py, 0, h - 1) * w + np.clip(px, 0, w - 1), 0)
            is_clear = inside & ~flat_occluded[j]
            is_reliable = inside & (flat_agreement[j] >= RELIABLE_FROM)
            first = (clear[d] < 0) & is_clear
            clear[d][first] = j[first]
            first = (reliable[d] < 0) & is_reliable
            reliable[d][first] = j[first]
    return ys, xs, clear, reliable


def colour_distance(colour, own, cand):
    dist = np.full(cand.shape, np.inf)
    for d in range(cand.shape[0]):
        has = cand[d] >= 0
        dist[d][has] = np.abs(colour[cand[d][has]] - own[has]).sum(1)
    return dist


def pick(cand, score):
    """The candidate of the lowest score (the first on a tie), and where there is one."""
    best = np.argmin(score, axis=0)
    return cand[best, np.arange(cand.shape[1])], np.isfinite(score.min(axis=0))


def fill(flow, other, colour, truth, rule):
    agreement, occluded = check(flow, other)
    ys, xs, clear, reliable = candidates(agreement, occluded)
    flat = flow.reshape(-1, 2)
    colour = colour.reshape(-1, 3)
    own = colour[ys * flow.shape[1] + xs]
    values = flow[ys, xs].copy()

    def take(cand, score):
        j, has = pick(cand, score)
        values[has] = flat[j[has]]

    if rule == "colour":
        take(clear, colour_distance(colour, own, clear))
    elif rule == "reliable":
        take(clear, colour_distance(colour, own, clear))
        take(reliable, colour_distance(colour, own, reliable))
    elif rule.startswith("union_"):
        penalty = float(rule[len("union_"):])
        cand = np.concatenate([clear, reliable])
        score = np.concatenate(
            [colour_distance(colour, own, clear) + penalty, colour_distance(colour, own, reliable)]
        )
        take(cand, score)
    elif rule in ("oracle_clear", "oracle_reliable"):
        if truth is None:
            return None, None
        cand = clear if rule == "oracle_clear" else reliable
        target = truth[ys, xs]
        score = np.full(cand.shape, np.inf)
        for d in range(8):
            has = cand[d] >= 0
            score[d][has] = np.linalg.norm(flat[cand[d][has]] - target[has], axis=1)
        take(clear, colour_distance(colour, own, clear))
        take(cand, score)
    else:
        sys.exit(f"unknown rule {rule!r}")
    out = flow.copy()
    out[ys, xs] = values
    error = None
    if truth is not None and len(ys):
        error = float(np.linalg.norm(values - truth[ys, xs], axis=1).mean())
    return out, error


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pre", help="folder of the pipeline's flows without the fill")
    ap.add_argument("out", help="folder to write OUT/RULE/<name>_01.flo and _10.flo to")
    ap.add_argument("scenes", nargs="*", help="`closeup scene` folders")
    ap.add_argument("--pair", nargs=3, action="append", default=[], metavar=("NAME", "A", "B"),
                    help="a pair without truth: its name in PRE and its two images")
    ap.add_argument("--rules", default="colour,reliable,union_0.03,union_0.1,oracle_clear,"
                    "oracle_reliable", help="comma-separated rules (default: all)")
    args = ap.parse_args()
    rules = args.rules.split(",")
    cases = []
    for d in args.scenes:
        name = os.path.basename(os.path.normpath(d))
        images = [read_rgb(os.path.join(d, f"view_{i}.png")) for i in (0, 1)]
        truth = [read_flo(os.path.join(d, f"flow_{s}.flo")) for s in ("01", "10")]
        cases.append((name, images, truth))
    for name, a, b in args.pair:
        cases.append((name, [read_rgb(a), read_rgb(b)], [None, None]))
    for name, images, truth in cases:
        flows = [read_flo(os.path.join(args.pre, f"{name}_{s}.flo")) for s in ("01", "10")]
        line = f"{name:10s}"
        for rule in rules:
            outs, errors = [], []
            for d in (0, 1):
                out, error = fill(flows[d], flows[1 - d], images[d], truth[d], rule)
                outs.append(out)
                errors.append(error)
            if outs[0] is None:
                continue
            folder = os.path.join(args.out, rule)
            os.makedirs(folder, exist_ok=True)
            for s, out in zip(("01", "10"), outs):
                write_flo(os.path.join(folder, f"{name}_{s}.flo"), out)
            if errors[0] is not None:
                line += f"  {rule} {errors[0]:.2f}/{errors[1]:.2f}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
