"""isotet: quality tetrahedral meshes from numpy masks, label volumes and surfaces.

The functions run isotet's C++ chain in memory (METHOD.md: signed distance map, graded BCC
candidate, compression, quality report) and return plain numpy arrays:

    >>> import numpy as np, isotet
    >>> i, j, k = np.mgrid[:32, :32, :32]
    >>> mask = (i - 15.5) ** 2 + (j - 15.5) ** 2 + (k - 15.5) ** 2 < 10 ** 2
    >>> mesh = isotet.mesh_volume(mask, spacing=(0.5, 0.5, 0.5), tets=5000)
    >>> mesh.points.shape, mesh.tets.shape, mesh.quality["MiDA"]

World coordinates are NIfTI's: world = origin + direction · diag(spacing) · (i, j, k), for an
array indexed [i, j, k] as nibabel's get_fdata() returns it; or pass affine= (the 4x4 of
img.affine) instead of spacing/origin/direction.

Errors: bad arguments and unusable data raise ValueError naming the argument; a request over the
memory limit (ISOTET_MEMORY_LIMIT, default 80% of RAM) raises MemoryError before allocating;
a numerical failure raises RuntimeError; Ctrl-C raises KeyboardInterrupt. The GIL is released while
the library works; progress(stage, fraction) is called from the calling thread.
"""

import json
import math

import numpy as np

from . import _isotet

__all__ = ["Mesh", "Sdm", "mesh_volume", "mesh_surface", "sdm_from_volume", "sdm_from_surface", "quality",
           "geometry_from_affine"]


def _report(text):
    """The quality-report --json object as a dict ("file" dropped; JSON null = +inf → math.inf)."""
    report = json.loads(text)
    report.pop("file", None)
    for key, value in report.items():
        if value is None:
            report[key] = math.inf
    return report


class Sdm:
    """A signed distance map: values float64 [i, j, k] in world units, negative inside, on the grid
    world = origin + direction · diag(spacing) · (i, j, k)."""

    def __init__(self, d):
        self.values = d["values"]
        self.spacing = tuple(d["spacing"])
        self.origin = tuple(d["origin"])
        self.direction = np.asarray(d["direction"])

    @property
    def affine(self):
        """The 4x4 index → world matrix (NIfTI's sform, nibabel's img.affine)."""
        a = np.eye(4)
        a[:3, :3] = self.direction * np.asarray(self.spacing)[None, :]
        a[:3, 3] = self.origin
        return a

    def __repr__(self):
        return f"isotet.Sdm(shape={self.values.shape}, spacing={self.spacing}, origin={self.origin})"


class Mesh:
    """A tet mesh: points float64 (N, 3) in world units, tets int64 (M, 4) positively oriented,
    labels int64 (M,) (the region of each tet: the label meshed, 1 for a mask, surface or
    threshold), quality (dict, the keys of quality-report --json), sdm (the Sdm meshed)."""

    def __init__(self, d, label=None):
        self.points = d["points"]
        self.tets = d["tets"]
        self.labels = d["labels"]
        if label is not None and float(label).is_integer():
            self.labels = np.full(len(self.tets), int(label), dtype=np.int64)
        self.quality = _report(d["quality_json"])
        self.sdm = Sdm(d["sdm"])
        self.lattice_spacing = d["spacing"]
        self.candidate_tets = d["candidate_tets"]
        self.seconds = dict(zip(("sdm", "candidate", "compress", "quality"), d["seconds"]))

    def to_meshio(self):
        """A meshio.Mesh with cell_data "region" (write .vtu, .msh, .xdmf for ParaView, Gmsh, dolfinx)."""
        import meshio

        return meshio.Mesh(self.points, [("tetra", self.tets)], cell_data={"region": [self.labels]})

    def __repr__(self):
        return f"isotet.Mesh({len(self.points)} points, {len(self.tets)} tets, MiDA {self.quality['MiDA']:.2f} deg)"


def geometry_from_affine(affine):
    """(spacing, origin, direction) of a 4x4 index → world matrix: spacing = the column norms of its
    3x3 part, direction = the normalised columns (must be orthogonal: no shear), origin = the last
    column. ValueError naming `affine` otherwise."""
    a = np.asarray(affine, dtype=np.float64)
    if a.shape != (4, 4):
        raise ValueError(f"affine: expected a 4x4 matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("affine: not finite (NaN or inf)")
    if np.max(np.abs(a[3] - (0, 0, 0, 1))) > 1e-9:
        raise ValueError(f"affine: the last row must be (0, 0, 0, 1), got {tuple(a[3])}")
    m = a[:3, :3]
    spacing = np.linalg.norm(m, axis=0)
    if not np.all(spacing > 0):
        raise ValueError("affine: a column of the 3x3 part is zero (zero spacing)")
    direction = m / spacing[None, :]
    off = np.max(np.abs(direction.T @ direction - np.eye(3)))
    if off > 1e-6:
        raise ValueError(f"affine: the 3x3 part is not orthogonal (sheared; |DᵀD − I| = {off:.3g} > 1e-6)")
    return tuple(spacing), tuple(a[:3, 3]), direction


def _geometry(spacing, origin, direction, affine):
    if affine is not None:
        if spacing is not None or origin is not None or direction is not None:
            raise ValueError("affine: give affine or spacing/origin/direction, not both")
        return geometry_from_affine(affine)
    spacing = (1.0, 1.0, 1.0) if spacing is None else spacing
    origin = (0.0, 0.0, 0.0) if origin is None else origin
    direction = np.eye(3) if direction is None else direction
    out = []
    for name, value, shape in (("spacing", spacing, (3,)), ("origin", origin, (3,)), ("direction", direction, (3, 3))):
        try:
            v = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"{name}: not numbers ({e})") from None
        if v.shape != shape:
            raise ValueError(f"{name}: expected shape {shape}, got {v.shape}")
        out.append(v)
    return tuple(out)


def _labels(label, labels):
    if labels is None:
        return None
    if np.isscalar(labels):
        raise ValueError("labels: expected a list of labels (use label= for one)")
    try:
        return [float(x) for x in labels]
    except (TypeError, ValueError) as e:
        raise ValueError(f"labels: not numbers ({e})") from None


def _array(value, name):
    if not isinstance(value, np.ndarray):
        try:
            value = np.asarray(value)
        except Exception as e:  # ragged lists and the like
            raise ValueError(f"{name}: not an array ({e})") from None
    if value.dtype.kind in "biuf" and not value.dtype.isnative:  # big-endian data (some NIfTI/NRRD readers)
        value = value.astype(value.dtype.newbyteorder("="))
    return value


def mesh_volume(array, spacing=None, origin=None, direction=None, affine=None, label=None, labels=None,
                threshold=None, largest_component=False, tets=0, levels=2, measure="eig", gamma=0.5,
                lattice_spacing=0.0, progress=None):
    """Mesh a mask, label or scalar volume (or an SDM) into a quality tet mesh; returns a Mesh.

    array: 3-D numpy array indexed [i, j, k] (nibabel's get_fdata() order), C or Fortran order.
      bool / integer: a mask, the object = the non-zero voxels, or those equal to `label`, or
      those whose value is in `labels`. float: a signed distance map (world units, negative
      inside) unless `threshold` (object = voxels >= threshold) or `label`/`labels` is given;
      a 0/1 float mask from get_fdata() needs threshold=0.5 (or astype(np.uint8)).
    labels=[a, b, ...]: the UNION of these labels is meshed as ONE region (per-label regions with
      shared interfaces are not implemented yet); label=a: that label alone.
    spacing, origin, direction (3x3, columns = the world directions of i, j, k; orthonormal) or
      affine (4x4): world = origin + direction · diag(spacing) · (i, j, k). Defaults: 1, 0, identity.
    largest_component: keep only the largest 6-connected component of the object.
    tets: about this many tets (0: the candidate's default size); levels: red refinement levels
      near the surface; lattice_spacing: the coarse BCC spacing h in world units (instead of tets).
    measure ('eig', 'log', 'tr') and gamma (> 0): the compression's quality term (METHOD.md).
    progress: optional callable(stage: str, fraction: float), fractions rising 0..1 per stage.
    Errors: ValueError (bad arguments, unusable data), MemoryError (over the memory limit, before
    allocating), RuntimeError (numerical failure), KeyboardInterrupt (Ctrl-C).
    """
    array = _array(array, "array")
    s, o, d = _geometry(spacing, origin, direction, affine)
    r = _isotet.mesh_volume(array, s, o, d, None if label is None else float(label), _labels(label, labels),
                            None if threshold is None else float(threshold), bool(largest_component), int(tets),
                            float(lattice_spacing), int(levels), str(measure), float(gamma), progress)
    return Mesh(r, label=label)


def mesh_surface(vertices, faces, tets=0, resolution=0, voxel_size=0.0, levels=2, measure="eig", gamma=0.5,
                 lattice_spacing=0.0, progress=None):
    """Mesh the inside of a triangle surface; returns a Mesh (labels all 1).

    vertices: (N, 3) floats, world units; faces: (F, 3) integer indices, counter-clockwise seen from
    outside (a clockwise mesh works too; small holes are closed by the winding number).
    resolution: SDM cells along the longest axis (8..4096; 0: 128, or from tets); voxel_size: the
    SDM voxel in world units instead. tets, levels, measure, gamma, lattice_spacing, progress: as
    in mesh_volume. Errors as in mesh_volume.
    """
    r = _isotet.mesh_surface(_array(vertices, "vertices"), _array(faces, "faces"), int(tets), int(resolution),
                             float(voxel_size), float(lattice_spacing), int(levels), str(measure), float(gamma),
                             progress)
    return Mesh(r)


def sdm_from_volume(array, spacing=None, origin=None, direction=None, affine=None, label=None, labels=None,
                    threshold=None, largest_component=False, raw=False, progress=None):
    """The sub-voxel signed distance map of a mask (sdm-from-mask; METHOD.md "Binary mask → SDM").

    Arguments as in mesh_volume (a float array needs threshold or label); raw: only the shifted
    EDT (no spline fit). Returns an Sdm on the input's grid: values float64 [i, j, k], world units,
    negative inside, with spacing, origin, direction and affine.
    """
    array = _array(array, "array")
    s, o, d = _geometry(spacing, origin, direction, affine)
    return Sdm(_isotet.sdm_from_volume(array, s, o, d, None if label is None else float(label), _labels(label, labels),
                                       None if threshold is None else float(threshold), bool(largest_component),
                                       bool(raw), progress))


def sdm_from_surface(vertices, faces, voxel_size=0.0, resolution=128, padding=16, exact=False, progress=None):
    """The signed distance map of a triangle surface (sdm-from-mesh): an axis-aligned grid of cubic
    voxels (voxel_size, or resolution cells along the longest axis) over the bounding box plus
    `padding` voxels. Returns an Sdm (values float64 [i, j, k], negative inside)."""
    return Sdm(_isotet.sdm_from_surface(_array(vertices, "vertices"), _array(faces, "faces"), float(voxel_size),
                                        int(resolution), int(padding), bool(exact), progress))


def quality(points, tets, bins=18):
    """The quality report of a tet mesh, as quality-report --json computes it (METHOD.md "Reported
    mesh metrics"): a dict with n_vertices, n_tets, n_inverted, MiDA, MaDA (degrees), MaAR, AvAR,
    MaRE, AvRE, boundary_triangles, boundary_closed_manifold, euler, components, volume,
    histogram_bin_deg, min_dihedral_histogram (`bins` bins over 0..180 degrees), ...
    A flat tet gives AR = RE = math.inf. points (N, 3) floats; tets (M, 4) integer indices."""
    return _report(_isotet.quality(_array(points, "points"), _array(tets, "tets"), int(bins)))
