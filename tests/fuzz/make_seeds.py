#!/usr/bin/env python3
"""Writes the small hand-made seed inputs in tests/fuzz/corpus/<target>/seed_*.

Real files from samples/ are added by ./run at fuzz time; these seeds cover the variants the
samples lack (binary/ASCII, endianness, gzip, NIfTI-1/2, every surface format). Regression
inputs (crash-*, oom-*, timeout-*) are committed beside them and never regenerated.
Run: python3 tests/fuzz/make_seeds.py   (deterministic: same bytes every run)
"""
import base64
import gzip
import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "corpus")

# Two positively oriented tets sharing a face, labels 1 and 2.
V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]
T = [(0, 1, 2, 3), (1, 2, 4, 3)]
L = [1, 2]
F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]  # boundary of tet 0 as a surface


def put(target, name, data):
    folder = os.path.join(CORPUS, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, "seed_" + name), "wb") as f:
        f.write(data)


def gz(data):
    return gzip.compress(data, mtime=0)


# --- VTK legacy -------------------------------------------------------------------------------
def vtk_tets(binary, with_data=True):
    out = b"# vtk DataFile Version 3.0\nfuzz seed\n" + (b"BINARY\n" if binary else b"ASCII\n")
    out += b"DATASET UNSTRUCTURED_GRID\n" + f"POINTS {len(V)} double\n".encode()
    if binary:
        out += b"".join(struct.pack(">3d", *p) for p in V) + b"\n"
    else:
        out += "".join(f"{x} {y} {z}\n" for x, y, z in V).encode()
    out += f"CELLS {len(T)} {5 * len(T)}\n".encode()
    if binary:
        out += b"".join(struct.pack(">5i", 4, *t) for t in T) + b"\n"
    else:
        out += "".join("4 %d %d %d %d\n" % t for t in T).encode()
    out += f"CELL_TYPES {len(T)}\n".encode()
    out += (struct.pack(">%di" % len(T), *[10] * len(T)) + b"\n") if binary else b"10\n" * len(T)
    if with_data:
        out += f"CELL_DATA {len(T)}\nSCALARS region int 1\nLOOKUP_TABLE default\n".encode()
        out += (struct.pack(">%di" % len(T), *L) + b"\n") if binary else "".join(f"{l}\n" for l in L).encode()
        out += f"POINT_DATA {len(V)}\nSCALARS sdm float 1\nLOOKUP_TABLE default\n".encode()
        vals = [0.5, -0.25, 1.0, 2.0, -1.0]
        out += (struct.pack(">%df" % len(V), *vals) + b"\n") if binary else "".join(f"{v}\n" for v in vals).encode()
    return out


def vtk_surface(binary):
    out = b"# vtk DataFile Version 3.0\nfuzz seed\n" + (b"BINARY\n" if binary else b"ASCII\n")
    out += b"DATASET POLYDATA\n" + b"POINTS 4 float\n"
    if binary:
        out += b"".join(struct.pack(">3f", *p) for p in V[:4]) + b"\n"
    else:
        out += "".join(f"{x} {y} {z}\n" for x, y, z in V[:4]).encode()
    out += f"POLYGONS {len(F)} {4 * len(F)}\n".encode()
    if binary:
        out += b"".join(struct.pack(">4i", 3, *f) for f in F) + b"\n"
    else:
        out += "".join("3 %d %d %d\n" % f for f in F).encode()
    return out


put("fuzz_vtk", "tets_ascii.vtk", vtk_tets(False))
put("fuzz_vtk", "tets_binary.vtk", vtk_tets(True))
put("fuzz_vtk", "tets_plain.vtk", vtk_tets(False, with_data=False))
put("fuzz_vtk", "surface_ascii.vtk", vtk_surface(False))
put("fuzz_vtk", "surface_binary.vtk", vtk_surface(True))

# --- Medit ------------------------------------------------------------------------------------
medit = "MeshVersionFormatted 2\n# comment\nDimension 3\nVertices\n%d\n" % len(V)
medit += "".join(f"{x} {y} {z} 0\n" for x, y, z in V)
medit += "Tetrahedra\n%d\n" % len(T) + "".join("%d %d %d %d %d\n" % (*[i + 1 for i in t], l) for t, l in zip(T, L))
medit += "Triangles\n1\n1 3 2 7\nEnd\n"
put("fuzz_medit", "tets.mesh", medit)
put("fuzz_medit", "tets_v1.mesh", medit.replace("MeshVersionFormatted 2", "MeshVersionFormatted 1"))

# --- TetGen pair: .node, "\n=\n", .ele ----------------------------------------------------------
node = "# nodes\n%d 3 1 1\n" % len(V) + "".join(f"{n} {x} {y} {z} 0.5 1\n" for n, (x, y, z) in enumerate(V))
ele = "%d 4 1\n" % len(T) + "".join("%d %d %d %d %d %d\n" % (n, *t, l) for n, (t, l) in enumerate(zip(T, L)))
put("fuzz_tetgen", "zero_based.pair", node + "\n=\n" + ele)
node1 = "%d 3 0 0\n" % len(V) + "".join(f"{n + 1} {x} {y} {z}\n" for n, (x, y, z) in enumerate(V))
ele1 = "%d 4 0\n" % len(T) + "".join("%d %d %d %d %d\n" % (n + 1, *[i + 1 for i in t]) for n, t in enumerate(T))
put("fuzz_tetgen", "one_based.pair", node1 + "\n=\n" + ele1)

# --- Gmsh MSH 4.1 -----------------------------------------------------------------------------
def msh(binary):
    out = b"$MeshFormat\n4.1 %d 8\n" % (1 if binary else 0)
    if binary:
        out += struct.pack("<i", 1) + b"\n"
    out += b"$EndMeshFormat\n$PhysicalNames\n2\n3 1 \"region_1\"\n3 2 \"region_2\"\n$EndPhysicalNames\n"
    if binary:
        ent = struct.pack("<4Q", 0, 0, 0, 2)
        for tag in (1, 2):
            ent += struct.pack("<i6dQiQ", tag, 0, 0, 0, 1, 1, 1, 1, tag, 0)
        out += b"$Entities\n" + ent + b"\n$EndEntities\n"
        nodes = struct.pack("<4Q", 1, len(V), 1, len(V)) + struct.pack("<iiiQ", 3, 1, 0, len(V))
        nodes += struct.pack("<%dQ" % len(V), *range(1, len(V) + 1))
        nodes += b"".join(struct.pack("<3d", *p) for p in V)
        out += b"$Nodes\n" + nodes + b"\n$EndNodes\n"
        els = struct.pack("<4Q", 2, len(T), 1, len(T))
        for n, t in enumerate(T):
            els += struct.pack("<iiiQ", 3, n + 1, 4, 1) + struct.pack("<5Q", n + 1, *[i + 1 for i in t])
        out += b"$Elements\n" + els + b"\n$EndElements\n"
        return out
    out += b"$Entities\n0 0 0 2\n1 0 0 0 1 1 1 1 1 0\n2 0 0 0 1 1 1 1 2 0\n$EndEntities\n"
    out += b"$Nodes\n1 %d 1 %d\n3 1 0 %d\n" % (len(V), len(V), len(V))
    out += "".join(f"{n + 1}\n" for n in range(len(V))).encode()
    out += "".join(f"{x} {y} {z}\n" for x, y, z in V).encode() + b"$EndNodes\n"
    out += b"$Elements\n2 %d 1 %d\n" % (len(T), len(T))
    for n, t in enumerate(T):
        out += b"3 %d 4 1\n%d %d %d %d %d\n" % (n + 1, n + 1, *[i + 1 for i in t])
    out += b"$EndElements\n$ElementData\n1\n\"quality\"\n1\n0\n3\n0\n1\n2\n1 0.5\n2 0.75\n$EndElementData\n"
    out += b"$NodeData\n1\n\"sdm\"\n1\n0\n3\n0\n1\n5\n1 0\n2 1\n3 2\n4 3\n5 4\n$EndNodeData\n"
    return out


put("fuzz_gmsh", "tets_ascii.msh", msh(False))
put("fuzz_gmsh", "tets_binary.msh", msh(True))

# --- NRRD -------------------------------------------------------------------------------------
def nrrd(type_name, fmt, values, encoding="raw", endian="little", extra=""):
    header = (f"NRRD0004\n# fuzz seed\ntype: {type_name}\ndimension: 3\nspace: left-posterior-superior\n"
              f"sizes: 3 2 2\nspace directions: (0.5,0,0) (0,0.5,0) (0,0,2)\nspace origin: (1,2,3)\n"
              f"endian: {endian}\nencoding: {encoding}\n{extra}\n")
    if encoding == "ascii":
        data = " ".join(str(v) for v in values).encode() + b"\n"
    else:
        data = struct.pack(("<" if endian == "little" else ">") + fmt * len(values), *values)
        if encoding == "gzip":
            data = gz(data)
    return header.encode() + data


vals = list(range(12))
put("fuzz_nrrd", "uint8_raw.nrrd", nrrd("uint8", "B", vals))
put("fuzz_nrrd", "int16_big.nrrd", nrrd("int16", "h", [v - 6 for v in vals], endian="big"))
put("fuzz_nrrd", "float_gzip.nrrd", nrrd("float", "f", [v * 0.5 - 1 for v in vals], encoding="gzip"))
put("fuzz_nrrd", "double_ascii.nrrd", nrrd("double", "d", [v * 0.25 for v in vals], encoding="ascii"))
put("fuzz_nrrd", "spacings.nrrd",
    b"NRRD0004\ntype: uint16\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 2.5\nencoding: raw\n"
    b"endian: little\n\n" + struct.pack("<8H", *range(8)))
put("fuzz_nrrd", "detached.nhdr",
    "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 3 2 2\nencoding: raw\ndata file: seed.raw\n")

# --- NIfTI-1 / NIfTI-2 --------------------------------------------------------------------------
def nifti1(datatype, bitpix, fmt, values, dims=(3, 2, 2)):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1, 0.5, 0.5, 2, 1, 1, 1, 1)
    struct.pack_into("<fff", h, 108, 352, 1, 0)
    h[123] = 2  # mm
    struct.pack_into("<hh", h, 252, 1, 1)
    struct.pack_into("<6f", h, 256, 0, 0, 0, 1, 2, 3)
    struct.pack_into("<12f", h, 280, 0.5, 0, 0, 1, 0, 0.5, 0, 2, 0, 0, 2, 3)
    h[344:348] = b"n+1\0"
    return bytes(h) + b"\0\0\0\0" + struct.pack("<" + fmt * len(values), *values)


def nifti2(datatype, bitpix, fmt, values, dims=(3, 2, 2)):
    h = bytearray(540)
    struct.pack_into("<i", h, 0, 540)
    h[4:12] = b"n+2\0\r\n\x1a\n"
    struct.pack_into("<hh", h, 12, datatype, bitpix)
    struct.pack_into("<8q", h, 16, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<8d", h, 104, 1, 0.5, 0.5, 2, 1, 1, 1, 1)
    struct.pack_into("<q", h, 168, 544)
    struct.pack_into("<dd", h, 176, 1, 0)
    struct.pack_into("<ii", h, 344, 1, 1)
    struct.pack_into("<6d", h, 352, 0, 0, 0, 1, 2, 3)
    struct.pack_into("<12d", h, 400, 0.5, 0, 0, 1, 0, 0.5, 0, 2, 0, 0, 2, 3)
    struct.pack_into("<i", h, 500, 2)
    return bytes(h) + b"\0\0\0\0" + struct.pack("<" + fmt * len(values), *values)


put("fuzz_nifti", "uint8.nii", nifti1(2, 8, "B", vals))
put("fuzz_nifti", "float.nii.gz", gz(nifti1(16, 32, "f", [v * 0.5 for v in vals])))
put("fuzz_nifti", "int16.nii", nifti1(4, 16, "h", [v - 6 for v in vals]))
put("fuzz_nifti", "nifti2_double.nii", nifti2(64, 64, "d", [v * 0.25 for v in vals]))

# --- Surfaces: PLY / OBJ / OFF / STL / glTF / GLB ---------------------------------------------
P = V[:4]
ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
ply += "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
ply += "".join(f"{x} {y} {z}\n" for x, y, z in P) + "".join("3 %d %d %d\n" % f for f in F)
put("fuzz_surface", "tet.ply", ply)
plyb = (b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        b"property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n")
plyb += b"".join(struct.pack("<3f", *p) for p in P) + b"".join(struct.pack("<B3i", 3, *f) for f in F)
put("fuzz_surface", "tet_binary.ply", plyb)
put("fuzz_surface", "tet.obj", "# obj\n" + "".join(f"v {x} {y} {z}\n" for x, y, z in P)
    + "".join("f %d %d %d\n" % tuple(i + 1 for i in f) for f in F))
put("fuzz_surface", "tet.off", "OFF\n4 4 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in P)
    + "".join("3 %d %d %d\n" % f for f in F))
stl = "solid tet\n"
for f in F:
    stl += " facet normal 0 0 0\n  outer loop\n" + "".join("   vertex %g %g %g\n" % P[i] for i in f)
    stl += "  endloop\n endfacet\n"
put("fuzz_surface", "tet.stl", stl + "endsolid tet\n")
stlb = b"binary stl".ljust(80, b" ") + struct.pack("<I", len(F))
for f in F:
    stlb += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *P[i]) for i in f) + b"\0\0"
put("fuzz_surface", "tet_binary.stl", stlb)

positions = b"".join(struct.pack("<3f", *p) for p in P)
indices = b"".join(struct.pack("<3H", *f) for f in F)
buffer = positions + indices


def gltf_json(uri):
    doc = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [1, 0, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]},
            {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(positions)},
                        {"buffer": 0, "byteOffset": len(positions), "byteLength": len(indices)}],
        "buffers": [{"byteLength": len(buffer)}],
    }
    if uri:
        doc["buffers"][0]["uri"] = uri
    return json.dumps(doc, separators=(",", ":")).encode()


put("fuzz_surface", "tet.gltf",
    gltf_json("data:application/octet-stream;base64," + base64.b64encode(buffer).decode()))
js = gltf_json(None)
js += b" " * (-len(js) % 4)
binchunk = buffer + b"\0" * (-len(buffer) % 4)
glb = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(js) + 8 + len(binchunk))
glb += struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(binchunk), b"BIN\0") + binchunk
put("fuzz_surface", "tet.glb", glb)


# --- fuzz_cli: command lines, one token a line (tests/fuzz/fuzz_cli.cpp); in/ holds its inputs --
CLI_SEEDS = {
    "mesh_convert_medit": ["mesh-convert", "in/cube6.vtk", "-o", "out.mesh"],
    "mesh_convert_boundary": ["mesh-convert", "-q", "--boundary", "in/bcc_block.vtk", "-o", "b.ply"],
    "mesh_convert_surface_glb": ["mesh-convert", "--surface", "in/ico.off", "-o", "ico.glb"],
    "mesh_convert_tetgen_stdout": ["mesh-convert", "in/cube.1.node", "--format", "vtk-ascii"],
    "mesh_convert_bad_format": ["mesh-convert", "in/cube6.mesh", "-o", "x.unknown"],
    "quality_report_json": ["quality-report", "in/cube6.vtk", "in/bcc_block.vtk", "--json"],
    "quality_report_fidelity": ["quality-report", "in/cube6.vtk", "--sdm", "in/small_box_sdm.nrrd",
                                "--ref-surface", "in/cube2_surface.vtk"],
    "quality_report_plot": ["quality-report", "in/two_tets_edge.vtk", "--plot", "q.svg", "--bins", "10",
                            "--annotate", "a.vtk", "--min-dihedral", "30"],
    "sdm_from_shape_sphere": ["sdm-from-shape", "sphere", "--radius", "0.5", "--voxel", "0.1", "-o", "s.nrrd"],
    "sdm_from_shape_torus": ["sdm-from-shape", "torus", "--major", "1", "--minor", "0.4", "--voxel", "0.2",
                             "--padding", "2", "-o", "t.nii.gz"],
    "sdm_from_mesh_obj": ["sdm-from-mesh", "in/ico.obj", "--resolution", "12", "-o", "i.nrrd"],
    "sdm_from_mesh_exact": ["sdm-from-mesh", "-q", "in/ico.ply", "--voxel", "0.2", "--exact", "-o", "i.nii"],
    "sdm_from_mask_label": ["sdm-from-mask", "in/mask.nrrd", "--label", "2", "--raw", "-o", "m.nrrd"],
    "sdm_from_mask_raw": ["sdm-from-mask", "in/mask.nrrd", "--threshold", "1", "--raw", "-o", "m.nhdr"],
    "candidate_bcc_cells": ["candidate-bcc", "in/small_box_sdm.nrrd", "--cells", "4", "--levels", "1", "-o", "c.vtk"],
    "candidate_bcc_uniform": ["candidate-bcc", "in/small_box_sdm.nrrd", "--spacing", "0.5", "--uniform",
                              "-o", "c.node"],
    "compress_box": ["compress", "in/cube6.vtk", "--sdm", "in/small_box_sdm.nrrd", "--iterations", "3",
                     "--rounds", "1", "-o", "c.mesh"],
    "tetmesh_surface": ["tetmesh", "in/ico.stl", "--resolution", "16", "--tets", "200", "-o", "t.msh",
                        "--surface", "t.glb"],
    "tetmesh_mask": ["tetmesh", "-q", "in/mask.nrrd", "--label", "1", "--spacing", "4", "--levels", "0",
                     "-o", "t.vtu"],
    "tetmesh_sdm_json": ["tetmesh", "in/small_box_sdm.nrrd", "--levels", "1", "--json", "--measure", "log"],
    "help": ["candidate-bcc", "--help"],
    "version": ["compress", "--version"],
    "usage_error": ["sdm-from-shape", "torus", "--major", "nan", "--bogus"],
}
for name, tokens in CLI_SEEDS.items():
    put("fuzz_cli", name, "\n".join(tokens) + "\n")

# fuzz_cli.dict (libFuzzer -dict, passed by ./run): every option name in tools/*.cpp, the tool
# names, the inputs in in/ and a few values, as "\n"-separated tokens.
import glob
import re

words = set()
for source in sorted(glob.glob(os.path.join(HERE, "..", "..", "tools", "*.cpp"))):
    text = open(source).read()
    for names in re.findall(r'add_(?:option|flag)\("(-[^"]*)"', text):
        words.update(names.split(","))
    for members in re.findall(r"IsMember\(\{([^}]*)\}", text):
        words.update(re.findall(r'"([^"]*)"', members))
words.update(["candidate-bcc", "compress", "mesh-convert", "quality-report", "sdm-from-mask",
              "sdm-from-mesh", "sdm-from-shape", "tetmesh", "--help", "--version", "-q", "-"])
words.update("in/" + f for f in ["cube6.vtk", "cube6.mesh", "two_tets_edge.vtk", "cube2_surface.vtk",
                                 "bcc_block.vtk", "small_box_sdm.nrrd", "cube.1.node", "cube.1.ele",
                                 "cube.1.face", "cube.poly", "ico.off", "ico.obj", "ico.ply", "ico.stl",
                                 "mask.nrrd"])
words.update(["o.vtk", "o.mesh", "o.msh", "o.vtu", "o.node", "o.nrrd", "o.nhdr", "o.nii", "o.nii.gz",
              "o.ply", "o.obj", "o.off", "o.stl", "o.gltf", "o.glb", "o.svg", "vtk-ascii", "msh-ascii",
              "tetgen", "0", "1", "2", "-1", "0.5", "1e9", "nan", "inf", "1e-300", "100000"])
with open(os.path.join(HERE, "fuzz_cli.dict"), "w") as f:
    f.write("# Generated by make_seeds.py: tokens for fuzz_cli (libFuzzer -dict).\n")
    for w in sorted(words):
        f.write('"\\x0A%s\\x0A"\n' % w.replace("\\", "\\\\").replace('"', '\\"'))
