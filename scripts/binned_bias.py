#!/usr/bin/python3
"""Where on a mesh each method reads the noise wrong: its vertices binned by a local size.

    /usr/bin/python3 scripts/binned_bias.py [OUT_DIR] [--mesh blade] [--set C] [--by thickness]

Reads a closed mesh of ../shared/data/meshes (VBNOISE_DATA overrides the folder) and the
estimates that scripts/validate.py left in OUT_DIR (default out/validation) for its vertices
(MESH_v_SET_METHOD.ply, in the mesh's vertex order), and bins the vertices by one of:
- thickness: the distance t from the vertex along its inward normal (area-weighted, the mesh
  wound outward) to the first triangle hit, the far wall of a thin part, in units of d (the
  vertices' mean nearest-neighbour distance). A last column gives what one sheet made of both
  walls would read, sqrt(1 + (t / 2 sigma)^2) - 1 with sigma the set's noise, where
  t < 3.5 sigma: thinner than that, diff's split (sheet_split) cannot part the walls;
- radius: r / sigma, with r the distance from the clean vertex to its k-th nearest (k = 100,
  as validate.py's estimates) and sigma the set's noise.
Prints a Markdown table: the vertices in each bin, each method's median reading with no noise
(set 0, units of d) and its median per-point estimate / truth - 1 at the chosen set.
"""

import argparse
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from validate import K, METHODS, read_ply_field  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
NOISE_D = {"A": 0.5, "B": 1.0, "C": 2.0}  # the sets' noise, units of d (validate.py)
BINS = {"thickness": [0, 1, 2, 3, 4, 6, 10, np.inf], "radius": [0, 2, 3, 4, 6, 8, 12, np.inf]}


def read_off(path):
    """Vertices (n x 3) and triangles (m x 3) of a triangulated OFF file."""
    words = Path(path).read_text().split()
    if words[0] != "OFF":
        sys.exit(f"{path}: not an OFF file")
    nv, nf = int(words[1]), int(words[2])
    vertices = np.array(words[4:4 + 3 * nv], float).reshape(nv, 3)
    faces = np.array(words[4 + 3 * nv:], int)[: 4 * nf].reshape(nf, 4)
    if (faces[:, 0] != 3).any():
        sys.exit(f"{path}: only triangles are read here")
    return vertices, faces[:, 1:]


def kth_distances(vertices, ks, chunk=256):
    """Distance from each vertex to its k-th nearest other vertex, one column per k in ks."""
    out = []
    for s in range(0, len(vertices), chunk):
        d2 = ((vertices[s:s + chunk, None, :] - vertices[None]) ** 2).sum(-1)
        d2[np.arange(len(d2)), np.arange(s, s + len(d2))] = np.inf
        part = np.partition(d2, [k - 1 for k in ks], axis=1)
        out.append(np.sqrt(part[:, [k - 1 for k in ks]]))
    return np.concatenate(out)


def thickness(vertices, faces, chunk=256):
    """Distance along each vertex's inward normal to the first triangle hit (inf: none)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    e1, e2 = b - a, c - a
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], np.cross(e1, e2))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    out = np.full(len(vertices), np.inf)
    for s in range(0, len(vertices), chunk):
        origin, direction = vertices[s:s + chunk, None, :], -normals[s:s + chunk, None, :]
        # Moller-Trumbore against every triangle at once.
        p = np.cross(direction, e2[None])
        det = (e1[None] * p).sum(-1)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tvec = origin - a[None]
        u = (tvec * p).sum(-1) * inv
        q = np.cross(tvec, e1[None])
        v = (direction * q).sum(-1) * inv
        t = (e2[None] * q).sum(-1) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9)
        out[s:s + chunk] = np.where(hit, t, np.inf).min(1)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out_dir", nargs="?", default=str(ROOT / "out" / "validation"))
    parser.add_argument("--mesh", default="blade")
    parser.add_argument("--set", default="C", choices=sorted(NOISE_D))
    parser.add_argument("--by", default="thickness", choices=sorted(BINS))
    args = parser.parse_args()
    data = Path(os.environ.get("VBNOISE_DATA", ROOT.parent / "shared" / "data"))
    mesh = data / "meshes" / f"{args.mesh}.off"
    out = Path(args.out_dir)
    if not mesh.exists():
        print(f"{mesh} is absent: nothing to measure")
        return
    if not (out / f"{args.mesh}_v_{args.set}_diff.ply").exists():
        sys.exit(f"{out} holds no {args.mesh}_v_{args.set} estimates: run scripts/validate.sh")
    vertices, faces = read_off(mesh)
    distances = kth_distances(vertices, [1, K])
    d = float(distances[:, 0].mean())
    sigma = NOISE_D[args.set]
    if args.by == "thickness":
        t = thickness(vertices, faces) / d
        print(f"{args.mesh}: {len(vertices)} vertices, d = {d:.4g}, median thickness"
              f" {np.median(t):.2f} d, {np.mean(t < 2 * sigma):.1%} of the vertices under"
              f" 2 sigma = {2 * sigma:g} d of set {args.set}\n")
    else:
        t = distances[:, 1] / (sigma * d)
        spread = " / ".join(f"{q:.2f}" for q in np.percentile(t * sigma, [10, 50, 90]))
        print(f"{args.mesh}: {len(vertices)} vertices, d = {d:.4g}, r / d at the 10th / 50th /"
              f" 90th percentile {spread}, {np.mean(t < 2):.1%} of the vertices with"
              f" r < 2 sigma at set {args.set}\n")
    zero = {m: read_ply_field(out / f"{args.mesh}_v_0_{m}.ply", "scalar_sigma") / d
            for m in METHODS}
    ratio = {}
    for m in METHODS:
        path = out / f"{args.mesh}_v_{args.set}_{m}.ply"
        ratio[m] = read_ply_field(path, "scalar_sigma") / read_ply_field(path, "scalar_true_sigma")
    sheet_column = args.by == "thickness"
    print(f"| {'t / d' if sheet_column else 'r / sigma'} | vertices | "
          + " | ".join(f"{m} set 0 (d)" for m in METHODS) + " | "
          + " | ".join(f"{m} set {args.set}" for m in METHODS)
          + (" | one sheet |" if sheet_column else " |"))
    print("|---|" + "---:|" * (1 + 2 * len(METHODS) + sheet_column))
    hit = np.isfinite(t)
    bins = BINS[args.by]
    rows = [(f"[{lo:g}, {hi:g})", hit & (t >= lo) & (t < hi), hi <= 3.5 * sigma)
            for lo, hi in zip(bins[:-1], bins[1:])]
    if not hit.all():
        rows.append(("no wall hit", ~hit, False))
    for label, inside, one_sheet in rows:
        if not inside.any():
            continue
        cells = [f"{np.nanmedian(zero[m][inside]):.2f}" for m in METHODS]
        cells += [f"{np.nanmedian(ratio[m][inside]) - 1:+.0%}" for m in METHODS]
        if sheet_column:
            sheet = np.median(np.sqrt(1 + (t[inside] / (2 * sigma)) ** 2)) - 1
            cells.append(f"{sheet:+.0%}" if one_sheet else "")
        print(f"| {label} | {inside.sum()} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
