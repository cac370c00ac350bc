#!/usr/bin/env python3
"""Which pixels' flow error costs a close-up: hybrid flows for `zoom_eval`'s ZOOM_FLO_DIR.

    ZOOM_DUMP=1 target/release/examples/zoom_eval [WxH] SCENE_DIR
    python3 scripts/zoom_flow_ablation.py SCENE_DIR NAME OUT [--dump target/zoom_eval]
    ZOOM_FLO_DIR=OUT/occluded target/release/examples/zoom_eval [WxH] SCENE_DIR

SCENE_DIR is a folder `closeup scene` wrote (flow_01.flo, flow_10.flo, occ_01.png, occ_10.png),
NAME the scene's name in the dump (the folder's name). Writes three variants of the pipeline's
flows, each as OUT/VARIANT/NAME_01.flo and NAME_10.flo:
  occluded  the estimate with the true flow on the pixels the scene marks occluded
  visible   the estimate with the true flow on the others
  truth     the true flow everywhere (the pipeline's confidence is still the estimate's)
and prints the estimate's error on each set.
"""
import argparse
import os
import sys

import numpy as np
from PIL import Image

FLO_TAG = 202021.25


def read_flo(path):
    with open(path, "rb") as f:
        if np.frombuffer(f.read(4), np.float32)[0] != FLO_TAG:
            sys.exit(f"{path}: not a .flo file")
        w, h = np.frombuffer(f.read(8), np.int32)
        data = np.frombuffer(f.read(), np.float32)
    if data.size != w * h * 2:
        sys.exit(f"{path}: {data.size} values for {w}x{h}")
    return data.reshape(h, w, 2).copy()


def write_flo(path, flow):
    h, w, _ = flow.shape
    with open(path, "wb") as f:
        f.write(np.float32(FLO_TAG).tobytes())
        f.write(np.int32([w, h]).tobytes())
        f.write(flow.astype(np.float32).tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene_dir")
    ap.add_argument("name")
    ap.add_argument("out")
    ap.add_argument("--dump", default="target/zoom_eval")
    args = ap.parse_args()
    for d in ("01", "10"):
        est = read_flo(os.path.join(args.dump, f"{args.name}_{d}.flo"))
        truth = read_flo(os.path.join(args.scene_dir, f"flow_{d}.flo"))
        if est.shape != truth.shape:
            sys.exit(f"{args.name}_{d}.flo is {est.shape[1]}x{est.shape[0]}, the scene's flow "
                     f"{truth.shape[1]}x{truth.shape[0]}")
        occ = np.array(Image.open(os.path.join(args.scene_dir, f"occ_{d}.png")))
        occ = (occ[..., 0] if occ.ndim == 3 else occ) > 127
        err = np.linalg.norm(est - truth, axis=2)
        print(f"{args.name} {d}: occluded {occ.mean() * 100:.1f} % of the pixels, AEPE there "
              f"{err[occ].mean():.3f} px, elsewhere {err[~occ].mean():.3f} px")
        variants = {
            "occluded": np.where(occ[..., None], truth, est),
            "visible": np.where(occ[..., None], est, truth),
            "truth": truth,
        }
        for variant, flow in variants.items():
            os.makedirs(os.path.join(args.out, variant), exist_ok=True)
            write_flo(os.path.join(args.out, variant, f"{args.name}_{d}.flo"), flow)


if __name__ == "__main__":
    main()
