#!/usr/bin/env python3
"""Checks tetmesh --labels region outputs against truths computed here from the tets alone.

usage: regions_check.py MESH.mesh BASE [LABEL=SURFACE.off ...]
  MESH.mesh: the mesh as Medit ASCII (tet refs = labels, Triangles refs = markers a*BASE+b, the
  outside being label 0). Checks: the Triangles of each marker are exactly the faces between a tet
  of label a and one of label b (or no tet, b = 0 outside) found by comparing the tets' faces, each
  once, oriented out of the region (out of a between two regions).
  LABEL=SURFACE.off: the region surfaces (ASCII OFF): each encloses its label's tet volume
  (divergence theorem), and together they hold every face between two regions twice, once in
  each direction.
Prints one line per check; exit 1 on the first failure."""
import collections
import sys


def read_medit(path):
    words = open(path).read().split()
    i, vertices, tets, tris = 0, [], [], []
    while i < len(words):
        w = words[i].lower()
        i += 1
        if w in ("vertices", "tetrahedra", "triangles"):
            n = int(words[i])
            i += 1
            per = {"vertices": 4, "tetrahedra": 5, "triangles": 4}[w]
            rows = [words[i + per * k: i + per * (k + 1)] for k in range(n)]
            i += per * n
            if w == "vertices":
                vertices = [tuple(float(x) for x in r[:3]) for r in rows]
            elif w == "tetrahedra":
                tets = [([int(x) - 1 for x in r[:4]], int(r[4])) for r in rows]
            else:
                tris = [([int(x) - 1 for x in r[:3]], int(r[3])) for r in rows]
        elif w == "dimension":
            i += 1
    return vertices, tets, tris


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def fail(message):
    print("FAIL: " + message, file=sys.stderr)
    sys.exit(1)


def main():
    mesh, base = sys.argv[1], int(sys.argv[2])
    V, tets, tris = read_medit(mesh)
    faces = collections.defaultdict(list)  # sorted face -> [(tet, apex)]
    volume = collections.defaultdict(float)
    for t, (v, label) in enumerate(tets):
        volume[label] += dot(sub(V[v[1]], V[v[0]]), cross(sub(V[v[2]], V[v[0]]), sub(V[v[3]], V[v[0]]))) / 6
        for f in range(4):
            faces[tuple(sorted(v[:f] + v[f + 1:]))].append((t, v[f]))
    truth = collections.defaultdict(set)  # (a, b) -> faces
    for key, uses in faces.items():
        labels = [tets[t][1] for t, _ in uses] + ([0] if len(uses) == 1 else [])
        if labels[0] != labels[1]:
            truth[tuple(sorted(labels))].add(key)
    got = collections.defaultdict(set)
    for v, marker in tris:
        pair = (marker // base, marker % base)
        key = tuple(sorted(v))
        if key in got[pair]:
            fail(f"marker {marker}: face {key} twice")
        got[pair].add(key)
        region = pair[1] if pair[0] == 0 else pair[0]
        apex = [a for t, a in faces[key] if tets[t][1] == region]
        if len(apex) != 1:
            fail(f"marker {marker}: face {key} is not a face of one tet of label {region}")
        if dot(cross(sub(V[v[1]], V[v[0]]), sub(V[v[2]], V[v[0]])), sub(V[apex[0]], V[v[0]])) >= 0:
            fail(f"marker {marker}: face {key} does not point out of label {region}")
    if dict(got) != dict(truth):
        fail(f"interface triangles per pair {sorted((p, len(s)) for p, s in got.items())} != "
             f"faces between labels {sorted((p, len(s)) for p, s in truth.items())}")
    print(f"ok: {len(tris)} triangles in {len(got)} pairs = the faces between labels, each once, outward: "
          + ", ".join(f"{a}|{b}: {len(s)}" for (a, b), s in sorted(got.items())))
    if len(sys.argv) <= 3:
        return
    directed = collections.Counter()
    for arg in sys.argv[3:]:
        label, path = arg.split("=", 1)
        words = open(path).read().split()
        nv, nf = int(words[1]), int(words[2])
        P = [tuple(float(x) for x in words[4 + 3 * k: 7 + 3 * k]) for k in range(nv)]
        at = 4 + 3 * nv
        enclosed = 0.0
        for k in range(nf):
            a, b, c = (P[int(x)] for x in words[at + 1: at + 4])
            at += 4
            enclosed += dot(a, cross(b, c)) / 6
            directed[(a, b, c)] += 1
        want = volume[int(label)]
        if abs(enclosed - want) > 1e-9 * max(1.0, abs(want)):
            fail(f"label {label}: {path} encloses {enclosed}, its tets {want}")
        print(f"ok: label {label}: {path} encloses {enclosed:.6f} = the tets' volume")
    between = sum(len(s) for (a, b), s in truth.items() if a != 0)
    twice = sum(1 for (a, b, c) in directed
                if sum(directed[k] for k in ((a, c, b), (c, b, a), (b, a, c))) == 1)
    if twice != 2 * between:
        fail(f"region surfaces: {twice} triangles with one opposite twin, expected 2 x {between} interface faces")
    print(f"ok: the region surfaces hold each of the {between} faces between two regions twice, opposite")


main()
