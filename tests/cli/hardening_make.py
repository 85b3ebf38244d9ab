#!/usr/bin/env python3
"""Input files for the hardening CLI tests (tests/cli/hardening_*.sh); all fast to make.

  hardening_make.py huge DIR          files whose headers declare ~10^12 items, one per reader
  hardening_make.py bomb DIR          gzip bombs: a few MB that inflate to 8 GiB
  hardening_make.py bigmesh N FILE    binary VTK tet mesh of an N^3 grid of cubes (6 tets each)
"""
import gzip
import json
import os
import struct
import sys
import zlib

HUGE = 10**12


def write(path, data):
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def nifti1_header(dims, datatype=2, bitpix=8):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<fff", h, 108, 352, 1, 0)
    h[344:348] = b"n+1\0"
    return bytes(h) + b"\0\0\0\0"


def nifti2_header(dims, datatype=2, bitpix=8):
    h = bytearray(540)
    struct.pack_into("<i", h, 0, 540)
    h[4:12] = b"n+2\0\r\n\x1a\n"
    struct.pack_into("<hh", h, 12, datatype, bitpix)
    struct.pack_into("<8q", h, 16, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<8d", h, 104, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<q", h, 168, 544)
    struct.pack_into("<dd", h, 176, 1, 0)
    return bytes(h) + b"\0\0\0\0"


def huge(folder):
    os.makedirs(folder, exist_ok=True)
    p = lambda name: os.path.join(folder, name)
    vtk = "# vtk DataFile Version 3.0\nhuge\n%s\nDATASET UNSTRUCTURED_GRID\n"
    # kind, file name, content
    files = [
        ("mesh", "points.vtk", vtk % "ASCII" + f"POINTS {HUGE} double\n0 0 0\n"),
        ("mesh", "points_binary.vtk", vtk % "BINARY" + f"POINTS {HUGE} float\n" + "\0" * 12),
        ("mesh", "cells.vtk", vtk % "ASCII" + "POINTS 4 double\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
         + f"CELLS {HUGE} {5 * HUGE}\n4 0 1 2 3\n"),
        ("mesh", "vertices.mesh", f"MeshVersionFormatted 2\nDimension 3\nVertices\n{HUGE}\n0 0 0 0\n"),
        ("mesh", "tets.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n"
         f"0 0 1 0\nTetrahedra\n{HUGE}\n1 2 3 4 0\nEnd\n"),
        ("surface", "vertices.ply", "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
         "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n" % HUGE),
        ("surface", "faces_binary.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
         "property float y\nproperty float z\nelement face %d\nproperty list uchar int vertex_indices\n"
         "end_header\n" % HUGE + "\0" * 36),
        ("surface", "huge.off", f"OFF\n{HUGE} {HUGE} 0\n0 0 0\n"),
        ("surface", "huge_binary.stl", "x" * 80),  # count patched below
        ("surface", "polygons.vtk", "# vtk DataFile Version 3.0\nhuge\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
         f"0 0 0\n1 0 0\n0 1 0\nPOLYGONS {HUGE} {4 * HUGE}\n3 0 1 2\n"),
        ("surface", "accessor.gltf", json.dumps({
            "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 4}]}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": HUGE, "type": "VEC3"}],
            "bufferViews": [{"buffer": 0, "byteLength": 12}],
            "buffers": [{"byteLength": 12, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}]})),
        ("volume", "raw.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 10000 10000 10000\nencoding: raw\n\n\0\0\0\0"),
        ("volume", "gzip.nrrd", b"NRRD0004\ntype: float\ndimension: 3\nsizes: 10000 10000 10000\nendian: little\nencoding: gzip\n\n"
         + gzip.compress(b"\0" * 4096, mtime=0)),
        ("volume", "detached.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 10000 10000 10000\nencoding: raw\n"
         "data file: detached.raw\n"),
        ("volume", "dims.nii", nifti1_header((10000, 10000, 10000)) + b"\0" * 64),
        ("volume", "dims.nii.gz", gzip.compress(nifti1_header((10000, 10000, 10000)) + b"\0" * 64, mtime=0)),
        ("volume", "dims2.nii", nifti2_header((10000, 10000, 10000)) + b"\0" * 64),
    ]
    listing = []
    for kind, name, content in files:
        write(p(name), content)
        listing.append(f"{kind} {name}")
    write(p("huge_binary.stl"), b"x" * 80 + struct.pack("<I", 0xFFFFFFFF) + b"\0" * 50)
    write(p("detached.raw"), b"\0" * 16)
    # TetGen pairs: huge .node count; valid .node with huge .ele count.
    write(p("nodes.node"), f"{HUGE} 3 0 0\n0 0 0 0\n")
    write(p("nodes.ele"), "1 4 0\n0 0 0 0 0\n")
    write(p("tets.node"), "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n")
    write(p("tets.ele"), f"{HUGE} 4 0\n0 0 1 2 3\n")
    listing += ["mesh nodes.node", "mesh tets.ele"]
    write(p("LIST"), "\n".join(listing) + "\n")


def gzip_members(prefix, total_bytes, member_bytes=1 << 30):
    """`prefix` then zeros up to total_bytes, as concatenated gzip members (each one a repeat of
    a 1 MiB full-flush deflate block), built without ever compressing more than 1 MiB."""
    chunk = 1 << 20
    zero = bytes(chunk)
    comp = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = comp.compress(zero) + comp.flush(zlib.Z_FULL_FLUSH)
    tail = comp.flush(zlib.Z_FINISH)
    crc = 0
    for _ in range(member_bytes // chunk):
        crc = zlib.crc32(zero, crc)
    header = b"\x1f\x8b\x08\x00\0\0\0\0\x02\xff"
    member = header + block * (member_bytes // chunk) + tail + struct.pack("<II", crc, member_bytes & 0xFFFFFFFF)
    first = gzip.compress(prefix, mtime=0)
    out = [first]
    for _ in range(total_bytes // member_bytes):
        out.append(member)
    return b"".join(out)


def bomb(folder):
    os.makedirs(folder, exist_ok=True)
    eight_gib = 8 << 30
    # Declared 2048^3 uint8 (8 GiB) and 8 GiB of gzip data behind it: refused (memory) or read, never OOM.
    big_nrrd = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2048 2048 2048\nencoding: gzip\n\n"
    write(os.path.join(folder, "declared_8g.nrrd"), big_nrrd + gzip_members(b"", eight_gib))
    write(os.path.join(folder, "declared_8g.nii.gz"), gzip_members(nifti1_header((2048, 2048, 2048)), eight_gib))
    # Declared 4^3 but 8 GiB behind it: the reader must stop after 64 samples.
    small_nrrd = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n"
    write(os.path.join(folder, "small_8g.nrrd"), small_nrrd + gzip_members(b"", eight_gib))
    write(os.path.join(folder, "small_8g.nii.gz"), gzip_members(nifti1_header((4, 4, 4)), eight_gib))


def bigmesh(n, path):
    """N^3 cubes, each split into 6 tets around the main diagonal (Kuhn), binary legacy VTK."""
    m = n + 1
    idx = lambda i, j, k: i + m * (j + m * k)
    pts = bytearray()
    for k in range(m):
        for j in range(m):
            for i in range(m):
                pts += struct.pack(">3d", i, j, k)
    kuhn = [(0, 1, 3, 7), (0, 1, 5, 7), (0, 2, 3, 7), (0, 2, 6, 7), (0, 4, 5, 7), (0, 4, 6, 7)]
    corner = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1), (1, 1, 1)]
    cells = bytearray()
    count = 0
    for k in range(n):
        for j in range(n):
            for i in range(n):
                c = [idx(i + a, j + b, k + d) for a, b, d in corner]
                for t in kuhn:
                    v = [c[x] for x in t]
                    # orient positively: swap the last two when the signed volume is negative
                    pa, pb, pc, pd = [corner[x] for x in t]
                    u = [pb[q] - pa[q] for q in range(3)]
                    w = [pc[q] - pa[q] for q in range(3)]
                    z = [pd[q] - pa[q] for q in range(3)]
                    det = (u[0] * (w[1] * z[2] - w[2] * z[1]) - u[1] * (w[0] * z[2] - w[2] * z[0])
                           + u[2] * (w[0] * z[1] - w[1] * z[0]))
                    if det < 0:
                        v[2], v[3] = v[3], v[2]
                    cells += struct.pack(">5i", 4, *v)
                    count += 1
    out = b"# vtk DataFile Version 3.0\nbig grid\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
    out += b"POINTS %d double\n" % (m ** 3) + bytes(pts) + b"\n"
    out += b"CELLS %d %d\n" % (count, 5 * count) + bytes(cells) + b"\n"
    out += b"CELL_TYPES %d\n" % count + struct.pack(">i", 10) * count + b"\n"
    write(path, out)


def mask(n, path):
    """N^3 uint8 label map, spacing 0.5: a ball of radius N/3 voxels (label 1) and a box (label 2)."""
    data = bytearray()
    c, r = (n - 1) / 2.0, n / 3.0
    for k in range(n):
        for j in range(n):
            for i in range(n):
                v = 1 if (i - c) ** 2 + (j - c) ** 2 + (k - c) ** 2 <= r * r else 0
                if min(i, j, k) >= n - n // 4 - 1 and max(i, j, k) < n - 1:
                    v = 2
                data.append(v)
    header = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: %d %d %d\nspacings: 0.5 0.5 0.5\nencoding: raw\n\n" % (n, n, n)
    write(path, header + bytes(data))


if __name__ == "__main__":
    if sys.argv[1] == "huge":
        huge(sys.argv[2])
    elif sys.argv[1] == "bomb":
        bomb(sys.argv[2])
    elif sys.argv[1] == "bigmesh":
        bigmesh(int(sys.argv[2]), sys.argv[3])
    elif sys.argv[1] == "mask":
        mask(int(sys.argv[2]), sys.argv[3])
    else:
        sys.exit("usage: hardening_make.py huge DIR | bomb DIR | bigmesh N FILE | mask N FILE")
