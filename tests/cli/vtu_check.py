#!/usr/bin/env python3
"""Reads a VTU tet mesh as VTK's XML format defines it (inline base64 "binary" arrays with a
UInt64 byte-count header, or ascii), independently of isotet's writer, and checks it: every cell
a tetrahedron (type 10, offsets 4, 8, ...), indices inside the points, every tet positively
oriented (signed volume > 0). Prints the counts and the volume; exit 1 with one line on failure.
usage: vtu_check.py FILE
"""
import base64
import struct
import sys
import xml.etree.ElementTree as ET

CODES = {"Float64": "d", "Float32": "f", "Int64": "q", "Int32": "i", "UInt8": "B", "UInt64": "Q"}


def array(node, little):
    code = CODES[node.get("type")]
    if node.get("format") == "ascii":
        return [float(x) if code in "df" else int(x) for x in node.text.split()]
    raw = base64.b64decode("".join(node.text.split()))
    order = "<" if little else ">"
    (length,) = struct.unpack(order + "Q", raw[:8])
    count = length // struct.calcsize(code)
    return list(struct.unpack(order + code * count, raw[8:8 + length]))


def main():
    path = sys.argv[1]
    root = ET.parse(path).getroot()
    if root.get("type") != "UnstructuredGrid" or root.get("header_type", "UInt32") != "UInt64":
        sys.exit(f"{path}: not an UnstructuredGrid with UInt64 headers")
    little = root.get("byte_order") == "LittleEndian"
    piece = root.find("UnstructuredGrid/Piece")
    n_points, n_cells = int(piece.get("NumberOfPoints")), int(piece.get("NumberOfCells"))
    arrays = {a.get("Name"): array(a, little) for a in piece.iter("DataArray")}
    points, conn, offsets, types = arrays["Points"], arrays["connectivity"], arrays["offsets"], arrays["types"]
    if len(points) != 3 * n_points or len(types) != n_cells or len(offsets) != n_cells or len(conn) != 4 * n_cells:
        sys.exit(f"{path}: array sizes do not match {n_points} points, {n_cells} cells")
    if any(t != 10 for t in types) or offsets != list(range(4, 4 * n_cells + 1, 4)):
        sys.exit(f"{path}: not all cells are tetrahedra")
    if any(not 0 <= v < n_points for v in conn):
        sys.exit(f"{path}: a cell refers to a point outside 0..{n_points - 1}")
    p = [points[3 * i:3 * i + 3] for i in range(n_points)]
    total, inverted = 0.0, 0
    for c in range(n_cells):
        a, b, cc, d = (p[v] for v in conn[4 * c:4 * c + 4])
        u = [b[k] - a[k] for k in range(3)]
        v = [cc[k] - a[k] for k in range(3)]
        w = [d[k] - a[k] for k in range(3)]
        six = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
        inverted += six <= 0
        total += six / 6
    print(f"{path}: {n_points} points, {n_cells} tets, {inverted} inverted, volume {total:.6g}")
    if inverted:
        sys.exit(f"{path}: {inverted} tets are not positively oriented")


if __name__ == "__main__":
    main()
