#!/usr/bin/python3
"""Set D scored against the noise the points really carry after the paper's 1% cancellation.

    /usr/bin/python3 scripts/cancelled_truth.py [OUT_DIR] [--profile MODEL]

The paper's protocol (and `vbnoise perturb`) sets to zero the 1% of displacements that are
largest in absolute value, over the whole model. At set D the noise rises along x, so nearly
all of the cancelled points lie at the noisy end, and the noise there is narrower than its
nominal sigma (the truth that `vbnoise compare` and docs/validation.md use). With N(0, s_i^2)
at point i and the cut tau set by sum_i P(|X_i| > tau) = 1% of the points, the noise left at
point i has the standard deviation

    s_i sqrt(erf(a / sqrt 2) - 2 a phi(a)),  a = tau / s_i,  phi the standard normal density

(0.957 s_i where the noise is uniform, as the paper says). This script reads the set D
estimates that scripts/validate.py left in OUT_DIR (default out/validation) and prints, for
every model and method, the Pearson correlation of the estimates with the nominal sigma and
with that effective one. --profile MODEL also prints, by tenths of the points along x, each
method's mean estimate over the effective sigma, and the realised RMS over it.
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from validate import METHODS, read_ply_field  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CANCEL = 0.01  # the share of displacements cancelled (perturb --cancel, the paper's 1%)
erf = np.vectorize(math.erf)


def effective_sigma(nominal):
    """The standard deviation left at each point after the largest CANCEL are cancelled."""
    target = math.floor(CANCEL * len(nominal))
    lo, hi = 0.0, 40.0 * nominal.max()
    for _ in range(100):  # bisection on the cut: the expected count above it falls with it
        tau = 0.5 * (lo + hi)
        above = (1.0 - erf(tau / (nominal * math.sqrt(2.0)))).sum()
        lo, hi = (tau, hi) if above > target else (lo, tau)
    a = tau / nominal
    density = np.exp(-0.5 * a * a) / math.sqrt(2.0 * math.pi)
    return nominal * np.sqrt(erf(a / math.sqrt(2.0)) - 2.0 * a * density)


def pearson(x, y):
    return float(np.corrcoef(x, y)[0, 1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out_dir", nargs="?", default=str(ROOT / "out" / "validation"))
    parser.add_argument("--profile", help="a model, e.g. torus: its ramp profile by tenths")
    args = parser.parse_args()
    out = Path(args.out_dir)
    models = sorted(p.name[: -len("_D_diff.ply")] for p in out.glob("*_D_diff.ply"))
    if not models:
        sys.exit(f"{out} holds no set D estimates: run scripts/validate.sh")
    print("Set D Pearson, against the nominal sigma / the sigma left after the cancellation:\n")
    print("| model | " + " | ".join(METHODS) + " |")
    print("|---|" + "---:|" * len(METHODS))
    for model in models:
        nominal = read_ply_field(out / f"{model}_D_diff.ply", "scalar_true_sigma")
        effective = effective_sigma(nominal)
        cells = []
        for method in METHODS:
            estimate = read_ply_field(out / f"{model}_D_{method}.ply", "scalar_sigma")
            ok = np.isfinite(estimate)
            cells.append(f"{pearson(estimate[ok], nominal[ok]):.4f} / "
                         f"{pearson(estimate[ok], effective[ok]):.4f}")
        print(f"| {model} | " + " | ".join(cells) + " |")
    if args.profile:
        print_profile(out, args.profile)


def print_profile(out, model):
    path = out / f"{model}_D_diff.ply"
    if not path.exists():
        sys.exit(f"{path} is absent")
    x = read_ply_field(path, "x")
    nominal = read_ply_field(path, "scalar_true_sigma")
    displacement = read_ply_field(path, "scalar_displacement")
    effective = effective_sigma(nominal)
    tenths = np.array_split(np.argsort(x, kind="stable"), 10)
    print(f"\n{model}, set D, by tenths of the points along x (the ramp's axis): the mean"
          " estimate over the mean effective sigma, and the realised RMS over the RMS of the"
          " nominal and of the effective sigma.\n")
    print("| | " + " | ".join(str(i + 1) for i in range(10)) + " |")
    print("|---|" + "---:|" * 10)
    rms = [np.sqrt(np.mean(displacement[t] ** 2)) for t in tenths]
    print("| realised / nominal | " + " | ".join(
        f"{r / np.sqrt(np.mean(nominal[t] ** 2)):.3f}" for r, t in zip(rms, tenths)) + " |")
    print("| realised / effective | " + " | ".join(
        f"{r / np.sqrt(np.mean(effective[t] ** 2)):.3f}" for r, t in zip(rms, tenths)) + " |")
    for method in METHODS:
        estimate = read_ply_field(out / f"{model}_D_{method}.ply", "scalar_sigma")
        print(f"| {method} | " + " | ".join(
            f"{np.nanmean(estimate[t]) / np.mean(effective[t]):.3f}" for t in tenths) + " |")


if __name__ == "__main__":
    main()
