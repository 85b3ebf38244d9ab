#!/usr/bin/env python3
"""Checks the body of an SDM file (NRRD float/double, raw/gzip/ascii) against an exact field or
another SDM, so the CLI tests read what the tools wrote, not only the header.

  sdm_check.py exact FILE SHAPE PARAMS... --tol T [--band B] [--stride S]
      max |phi - exact| over the samples (only where |exact| <= B when --band) must be <= T;
      SHAPE: sphere CX CY CZ R | box LOX LOY LOZ HIX HIY HIZ | torus R r (around z, centred 0).
  sdm_check.py upper FILE SHAPE PARAMS... --tol T
      outside the band the tools may write an upper bound: |phi| >= |exact| - T and the same sign.
  sdm_check.py differ A B --min D
      A and B are on the same grid and max |A - B| >= D (an option changed the output).
  sdm_check.py close A B --tol T [--band B]
      max |A - B| <= T (where |B| <= band).
  sdm_check.py mask-sphere FILE CX CY CZ R --tol T --band B
      sdm-from-mask of a voxelised sphere: the sign follows the mask at every voxel centre, and
      |phi - (|x - c| - R)| <= T within the band |exact| <= B (voxel units = world, spacing 1).
  sdm_check.py make-sphere-mask FILE N CX CY CZ R
      writes an N^3 uchar NRRD mask (spacing 1, origin 0) of |x - c| < R at the voxel centres.
Prints the figure it measured; exit 1 with one line when a check fails.
"""
import argparse
import gzip
import math
import re
import struct
import sys


def read_nrrd(path):
    data = open(path, "rb").read()
    end = data.find(b"\n\n")
    if end < 0:
        sys.exit(f"{path}: no NRRD header end")
    fields = {}
    for line in data[:end].decode("latin-1").splitlines()[1:]:
        if line.startswith("#") or ":" not in line:
            continue
        key, value = line.split(":", 1)
        fields[key.strip()] = value.strip().rstrip("=").strip()
    body = data[end + 2:]
    sizes = [int(s) for s in fields["sizes"].split()]
    dirs = [[float(x) for x in d.split(",")] for d in re.findall(r"\(([^)]*)\)", fields["space directions"])]
    origin = [float(x) for x in re.findall(r"\(([^)]*)\)", fields["space origin"])[0].split(",")]
    encoding = fields.get("encoding", "raw")
    n = sizes[0] * sizes[1] * sizes[2]
    if encoding == "ascii" or encoding == "text":
        values = [float(x) for x in body.split()]
    else:
        if encoding == "gzip" or encoding == "gz":
            body = gzip.decompress(body)
        code = {"float": "f", "double": "d", "uchar": "B", "unsigned char": "B", "uint8": "B"}[fields["type"]]
        order = ">" if fields.get("endian") == "big" else "<"
        values = list(struct.unpack(order + code * n, body[: n * struct.calcsize(code)]))
    if len(values) != n:
        sys.exit(f"{path}: {len(values)} values, header says {n}")
    return sizes, dirs, origin, values


def positions(sizes, dirs, origin, stride=1):
    for k in range(0, sizes[2], stride):
        for j in range(0, sizes[1], stride):
            for i in range(0, sizes[0], stride):
                x = [origin[a] + i * dirs[0][a] + j * dirs[1][a] + k * dirs[2][a] for a in range(3)]
                yield (i + sizes[0] * (j + sizes[1] * k)), x


def exact_field(shape, p):
    if shape == "sphere":
        cx, cy, cz, r = p
        return lambda x: math.dist(x, (cx, cy, cz)) - r
    if shape == "box":
        lo, hi = p[:3], p[3:]

        def box(x):
            q = [max(lo[a] - x[a], x[a] - hi[a]) for a in range(3)]
            outside = math.sqrt(sum(max(v, 0.0) ** 2 for v in q))
            return outside + min(max(q), 0.0)
        return box
    if shape == "torus":
        big, small = p
        return lambda x: math.hypot(math.hypot(x[0], x[1]) - big, x[2]) - small
    sys.exit(f"unknown shape {shape}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode")
    ap.add_argument("args", nargs="*")
    ap.add_argument("--tol", type=float)
    ap.add_argument("--band", type=float)
    ap.add_argument("--min", type=float)
    ap.add_argument("--stride", type=int, default=1)
    a = ap.parse_args()
    if a.mode == "make-sphere-mask":
        path, n = a.args[0], int(a.args[1])
        cx, cy, cz, r = map(float, a.args[2:6])
        vals = bytes(1 if math.dist((i, j, k), (cx, cy, cz)) < r else 0
                     for k in range(n) for j in range(n) for i in range(n))
        head = (f"NRRD0004\ntype: uchar\ndimension: 3\nsizes: {n} {n} {n}\nspace: right-anterior-superior\n"
                f"space directions: (1,0,0) (0,1,0) (0,0,1)\nspace origin: (0,0,0)\nencoding: raw\n\n")
        open(path, "wb").write(head.encode() + vals)
        return
    if a.mode in ("exact", "upper", "mask-sphere"):
        path = a.args[0]
        if a.mode == "mask-sphere":
            shape, params = "sphere", list(map(float, a.args[1:5]))
        else:
            shape, params = a.args[1], list(map(float, a.args[2:]))
        sizes, dirs, origin, values = read_nrrd(path)
        f = exact_field(shape, params)
        worst, where, count = 0.0, None, 0
        for index, x in positions(sizes, dirs, origin, a.stride):
            e, v = f(x), values[index]
            if a.mode == "mask-sphere" and (v < 0) != (e < 0) and e != 0:
                sys.exit(f"{path}: sign of phi {v:.4g} at {x} does not follow the mask (exact {e:.4g})")
            if a.mode == "upper":
                if (v < 0) != (e < 0) or abs(v) < abs(e) - a.tol:
                    sys.exit(f"{path}: phi {v:.6g} at {x} is not an upper bound of the exact {e:.6g}")
                count += 1
                continue
            if a.band is not None and abs(e) > a.band:
                continue
            count += 1
            if abs(v - e) > worst:
                worst, where = abs(v - e), x
        if a.mode == "upper":
            print(f"{path}: {count} samples, each an upper bound of |exact| with the exact sign")
            return
        if count == 0:
            sys.exit(f"{path}: no sample checked")
        print(f"{path}: max |phi - exact {shape}| = {worst:.6g} over {count} samples (at {where}), tolerance {a.tol}")
        if worst > a.tol:
            sys.exit(f"{path}: max error {worst:.6g} > {a.tol}")
        return
    if a.mode in ("differ", "close"):
        sa, da, oa, va = read_nrrd(a.args[0])
        sb, db, ob, vb = read_nrrd(a.args[1])
        if sa != sb or da != db or oa != ob:
            sys.exit(f"{a.args[0]} and {a.args[1]} are on different grids")
        diffs = [abs(x - y) for x, y in zip(va, vb) if a.band is None or abs(y) <= a.band]
        worst = max(diffs)
        print(f"{a.args[0]} vs {a.args[1]}: max |difference| {worst:.6g} over {len(diffs)} samples")
        if a.mode == "differ" and worst < a.min:
            sys.exit(f"{a.args[0]} and {a.args[1]} differ by at most {worst:.6g} < {a.min}: the option changed nothing")
        if a.mode == "close" and worst > a.tol:
            sys.exit(f"{a.args[0]} vs {a.args[1]}: {worst:.6g} > {a.tol}")
        return
    sys.exit(f"unknown mode {a.mode}")


if __name__ == "__main__":
    main()
