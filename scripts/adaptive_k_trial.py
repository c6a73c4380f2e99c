#!/usr/bin/python3
"""What a larger k where the noise is large against r would do, without building it.

    /usr/bin/python3 scripts/adaptive_k_trial.py [OUT_DIR] [--k2 300] [--ratios 0.22,0.25,0.3]
                                                 [--sets NAME ...]

Reads the noisy sets and the k = 100 diff estimates that scripts/validate.py left in OUT_DIR
(default out/validation; NAME is a set's file stem, as mannequin-devil_v_C), estimates each set
again with `vbnoise estimate --k K2` (into OUT_DIR/adaptive_k, reused when there), and mixes the
two per point: the k = K2 estimate where the k = 100 one reads above RATIO r, r the distance to
the point's 100th nearest neighbour in the noisy set, else the k = 100 one. Prints a Markdown
table of the bias against the realised RMS (compare's figure) for k = 100, k = K2 and each mix,
with the share of points that took k = K2. A per-point stand-in for a fit that widens its own
neighbourhood (docs/method-notes.md, "Noise large against r").
"""

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from validate import K, read_ply_field  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SETS = ["mannequin-devil_v_B", "mannequin-devil_v_C", "elephant_B", "elephant_C", "camel_v_B",
        "camel_v_C", "lion-head_v_B", "lion-head_v_C", "turbine_v_B", "turbine_v_C", "blade_v_C"]


def kth_distance(points, k):
    """Distance from each point to its k-th nearest other point (brute force, in blocks)."""
    out = np.empty(len(points))
    for start in range(0, len(points), 1500):
        block = points[start:start + 1500]
        squared = ((block[:, None, :] - points[None, :, :]) ** 2).sum(-1)
        out[start:start + 1500] = np.sqrt(np.partition(squared, k, axis=1)[:, k])
    return out


def bias(estimate, truth_path):
    """mean(estimate) / realised RMS - 1 over the inliers with an estimate, as compare's."""
    displacement = read_ply_field(truth_path, "scalar_displacement")
    ok = np.isfinite(read_ply_field(truth_path, "scalar_true_sigma")) & np.isfinite(estimate)
    return estimate[ok].mean() / np.sqrt(np.mean(displacement[ok] ** 2)) - 1


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out", nargs="?", default=str(ROOT / "out" / "validation"))
    parser.add_argument("--k2", type=int, default=300)
    parser.add_argument("--ratios", default="0.22,0.25,0.3")
    parser.add_argument("--sets", nargs="+", default=SETS)
    args = parser.parse_args()
    out = Path(args.out)
    if not out.is_dir():
        sys.exit(f"{out}: no validation outputs; run scripts/validate.sh first")
    ratios = [float(r) for r in args.ratios.split(",")]
    cli = ROOT / "build" / "vbnoise"
    (out / "adaptive_k").mkdir(exist_ok=True)
    print(f"| set | k = {K} | k = {args.k2} | " +
          " | ".join(f"above {r} r: bias, share" for r in ratios) + " |")
    print("|---|---:|---:|" + "---:|" * len(ratios))
    for name in args.sets:
        truth = out / f"{name}.ply"
        wide = out / "adaptive_k" / f"{name}_k{args.k2}.ply"
        if not wide.exists():
            subprocess.run([str(cli), "estimate", str(truth), "-o", str(wide), "--k",
                            str(args.k2), "--quiet"], check=True)
        narrow = read_ply_field(out / f"{name}_diff.ply", "scalar_sigma")
        widened = read_ply_field(wide, "scalar_sigma")
        points = np.stack([read_ply_field(truth, axis) for axis in "xyz"], 1)
        r = kth_distance(points, K)
        cells = [f"{bias(narrow, truth):+.1%}", f"{bias(widened, truth):+.1%}"]
        for ratio in ratios:
            use = narrow > ratio * r
            cells.append(f"{bias(np.where(use, widened, narrow), truth):+.1%}, {use.mean():.0%}")
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
