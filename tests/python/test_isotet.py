"""pytest tests of the Python module isotet (python/). ctest's python:pytest runs them with the
built package on PYTHONPATH; the truths are analytic (sphere volume and radius, the regular tet's
angles and ratios) or independent (meshio reading the files back)."""

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import isotet

R = 5.0                                   # world radius of the test sphere
CENTRE = np.array([10.0, -4.0, 3.0])      # its world centre
SPACING = np.array([0.5, 0.6, 0.55])      # anisotropic voxels
ANGLE = math.radians(30)
DIRECTION = np.array([[math.cos(ANGLE), -math.sin(ANGLE), 0.0],
                      [math.sin(ANGLE), math.cos(ANGLE), 0.0],
                      [0.0, 0.0, 1.0]])
SHAPE = (30, 30, 24)
# The grid's middle sample sits a fraction of a voxel off the centre.
ORIGIN = CENTRE - DIRECTION @ (SPACING * (np.array(SHAPE) - 1) / 2) + (0.13, -0.07, 0.05)


def world_of_samples(shape, spacing, origin, direction):
    ijk = np.stack(np.meshgrid(*[np.arange(n) for n in shape], indexing="ij"), axis=-1).astype(float)
    return origin + (ijk * spacing) @ direction.T  # world = origin + D · diag(s) · (i, j, k)


def sphere_mask():
    world = world_of_samples(SHAPE, SPACING, ORIGIN, DIRECTION)
    mask = np.linalg.norm(world - CENTRE, axis=-1) < R
    assert not mask[0].any() and not mask[-1].any() and not mask[:, :, 0].any() and not mask[:, :, -1].any()
    return mask


def boundary_vertices(tets):
    faces = np.sort(np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]], tets[:, [0, 1, 2]]]),
                    axis=1)
    unique, counts = np.unique(faces, axis=0, return_counts=True)
    return np.unique(unique[counts == 1])


def signed_volumes(points, tets):
    a, b, c, d = (points[tets[:, n]] for n in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6.0


@pytest.fixture(scope="module")
def sphere():
    calls = []
    mesh = isotet.mesh_volume(sphere_mask(), spacing=SPACING, origin=ORIGIN, direction=DIRECTION, tets=3000,
                              progress=lambda stage, fraction: calls.append((stage, fraction)))
    return mesh, calls


def test_sphere_mask_is_meshed_in_world_coordinates(sphere):
    mesh, _ = sphere
    assert mesh.points.dtype == np.float64 and mesh.points.shape[1] == 3
    assert mesh.tets.dtype == np.int64 and mesh.tets.shape[1] == 4
    assert mesh.labels.shape == (len(mesh.tets),) and np.all(mesh.labels == 1)
    q = mesh.quality
    assert q["n_inverted"] == 0 and q["n_tets"] == len(mesh.tets) and q["n_vertices"] == len(mesh.points)
    assert 1500 < q["n_tets"] < 6000
    # Every tet positively oriented, measured here independently of the report.
    vol = signed_volumes(mesh.points, mesh.tets)
    assert np.all(vol > 0)
    exact = 4.0 / 3.0 * math.pi * R ** 3
    assert abs(vol.sum() - exact) < 0.04 * exact  # measured -2.4 %: a voxelised sphere of 8-10 voxels radius, ~2900 tets
    assert q["volume"] == pytest.approx(vol.sum(), rel=1e-9)
    assert q["MiDA"] > 20.0 and q["MaDA"] < 160.0 and q["boundary_closed_manifold"]
    # World geometry: the boundary overlays the analytic sphere (centre and radius).
    b = mesh.points[boundary_vertices(mesh.tets)]
    voxel = SPACING.min()
    # The volume's centroid (the mean of the boundary vertices would weigh where they are dense).
    centroid = (vol[:, None] * mesh.points[mesh.tets].mean(axis=1)).sum(axis=0) / vol.sum()
    assert np.linalg.norm(centroid - CENTRE) < 0.2 * voxel
    radius = np.linalg.norm(b - CENTRE, axis=1)
    assert abs(radius.mean() - R) < 0.2 * voxel
    assert np.abs(radius - R).max() < 0.6 * voxel


def test_progress_fractions_rise_per_stage(sphere):
    _, calls = sphere
    stages = [s for s, _ in calls]
    assert any(s.startswith("sdm: ") for s in stages) and any(s.startswith("candidate: ") for s in stages)
    assert "compress" in stages
    last = {}
    for stage, fraction in calls:
        assert 0.0 <= fraction <= 1.0
        # A stage may start again at 0 (the SDM fit's two passes, the candidate's size trials).
        assert fraction >= last.get(stage, 0.0) or fraction == 0.0, (stage, last.get(stage), fraction)
        last[stage] = fraction
    assert all(f == 1.0 for f in last.values()), last


def test_affine_gives_the_same_geometry_as_spacing_origin_direction():
    mask = sphere_mask()
    affine = np.eye(4)
    affine[:3, :3] = DIRECTION * SPACING[None, :]
    affine[:3, 3] = ORIGIN
    a = isotet.sdm_from_volume(mask, affine=affine, raw=True)
    b = isotet.sdm_from_volume(mask, spacing=SPACING, origin=ORIGIN, direction=DIRECTION, raw=True)
    np.testing.assert_allclose(a.spacing, SPACING, rtol=1e-12)
    np.testing.assert_allclose(a.origin, ORIGIN, rtol=1e-12)
    np.testing.assert_allclose(a.direction, DIRECTION, atol=1e-12)
    np.testing.assert_allclose(a.affine, affine, atol=1e-12)
    # The column norms differ from SPACING in the last bit, which can break a tie between two
    # equidistant nearest zero-crossing voxels differently: equal up to that.
    assert np.array_equal(a.values < 0, b.values < 0)
    np.testing.assert_allclose(a.values, b.values, atol=0.1 * SPACING.min())


def test_sdm_from_volume_follows_the_mask_and_the_sphere():
    mask = sphere_mask()
    sdm = isotet.sdm_from_volume(mask, spacing=SPACING, origin=ORIGIN, direction=DIRECTION)
    assert sdm.values.shape == mask.shape and sdm.values.dtype == np.float64
    assert np.array_equal(sdm.values < 0, mask)  # sign at the voxel centres = the mask
    world = world_of_samples(SHAPE, SPACING, ORIGIN, DIRECTION)
    truth = np.linalg.norm(world - CENTRE, axis=-1) - R
    band = np.abs(truth) < 3 * SPACING.min()
    assert np.abs(sdm.values[band] - truth[band]).max() < 0.5 * SPACING.min()


def test_labels_union_is_one_region_and_label_selects_one():
    mask = sphere_mask()
    labels = np.zeros(SHAPE, dtype=np.int32)
    world = world_of_samples(SHAPE, SPACING, ORIGIN, DIRECTION)
    labels[mask & (world[..., 0] < CENTRE[0])] = 4
    labels[mask & (world[..., 0] >= CENTRE[0])] = 9
    union = isotet.sdm_from_volume(labels, spacing=SPACING, origin=ORIGIN, direction=DIRECTION, labels=[4, 9], raw=True)
    whole = isotet.sdm_from_volume(mask, spacing=SPACING, origin=ORIGIN, direction=DIRECTION, raw=True)
    np.testing.assert_array_equal(union.values, whole.values)
    half = isotet.sdm_from_volume(labels, spacing=SPACING, origin=ORIGIN, direction=DIRECTION, label=9, raw=True)
    assert np.array_equal(half.values < 0, labels == 9)


def b_input_is_fortran(mask):
    f = np.asfortranarray(mask.astype(np.int16))
    return f.flags.f_contiguous and not f.flags.c_contiguous


def test_c_and_fortran_order_and_dtypes_give_the_same_mesh():
    i, j, k = np.mgrid[:18, :20, :16]
    mask = (i - 8.7) ** 2 + (j - 9.6) ** 2 + (k - 7.4) ** 2 < 6.2 ** 2
    a = isotet.mesh_volume(mask, tets=1500)
    b = isotet.mesh_volume(np.asfortranarray(mask.astype(np.int16)), tets=1500)
    c = isotet.mesh_volume(np.ascontiguousarray(mask.astype(np.uint8).transpose(2, 1, 0)).transpose(2, 1, 0), tets=1500)
    assert b_input_is_fortran(mask)
    d = isotet.mesh_volume((3 * mask).astype(">i4"), label=3, tets=1500)  # big-endian samples
    for other in (b, c, d):
        np.testing.assert_array_equal(a.points, other.points)
        np.testing.assert_array_equal(a.tets, other.tets)
    # A float SDM (negative inside) is meshed as given: the analytic sphere's distance.
    phi = np.sqrt((i - 8.7) ** 2 + (j - 9.6) ** 2 + (k - 7.4) ** 2) - 6.2
    s = isotet.mesh_volume(phi, tets=1500)
    exact = 4.0 / 3.0 * math.pi * 6.2 ** 3
    assert s.quality["n_inverted"] == 0 and abs(s.quality["volume"] - exact) < 0.04 * exact


def icosphere(subdivisions):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    vertices = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(subdivisions):
        cache, faces = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = vertices[a] + vertices[b]
                vertices.append(m / np.linalg.norm(m))
                cache[key] = len(vertices) - 1
            return cache[key]

        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = faces
    return np.array(vertices), np.array(f, dtype=np.int64)


def test_icosphere_surface_is_meshed():
    v, f = icosphere(3)
    v = 2.0 * v + (1.0, 2.0, 3.0)
    # The polyhedron's exact volume: signed tets from its centre.
    a, b, c = (v[f[:, n]] - (1.0, 2.0, 3.0) for n in range(3))
    exact = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    assert exact > 0  # counter-clockwise from outside
    mesh = isotet.mesh_surface(v, f, tets=2500, resolution=40)
    q = mesh.quality
    assert q["n_inverted"] == 0 and q["boundary_closed_manifold"] and q["MiDA"] > 20.0
    assert abs(q["volume"] - exact) < 0.03 * exact
    radius = np.linalg.norm(mesh.points[boundary_vertices(mesh.tets)] - (1.0, 2.0, 3.0), axis=1)
    assert np.abs(radius - 2.0).max() < 0.05 * 2.0
    sdm = isotet.sdm_from_surface(v, f, resolution=24)
    world = world_of_samples(sdm.values.shape, np.asarray(sdm.spacing), np.asarray(sdm.origin), sdm.direction)
    truth = np.linalg.norm(world - (1.0, 2.0, 3.0), axis=-1) - 2.0
    # The polyhedron lies within 2·(1 − cos(half an edge angle)) ≈ 0.005 of the sphere.
    assert np.abs(sdm.values - truth).max() < 0.01 + 0.3 * sdm.spacing[0]


def regular_tet():
    p = np.array([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)], dtype=float)
    t = np.array([[0, 1, 2, 3]])
    if signed_volumes(p, t)[0] < 0:
        t = t[:, [1, 0, 2, 3]]
    return p, t


def test_quality_of_a_regular_tet_is_exact():
    p, t = regular_tet()
    q = isotet.quality(p, t)
    mida = math.degrees(math.acos(1.0 / 3.0))
    assert q["MiDA"] == pytest.approx(mida, abs=1e-9) and q["MaDA"] == pytest.approx(mida, abs=1e-9)
    assert q["MaAR"] == pytest.approx(math.sqrt(1.5), rel=1e-12) and q["AvAR"] == pytest.approx(math.sqrt(1.5), rel=1e-12)
    assert q["MaRE"] == pytest.approx(math.sqrt(6) / 4, rel=1e-12) and q["AvRE"] == pytest.approx(math.sqrt(6) / 4, rel=1e-12)
    assert q["volume"] == pytest.approx((2 * math.sqrt(2)) ** 3 / (6 * math.sqrt(2)), rel=1e-12)
    assert q["n_inverted"] == 0 and q["n_tets"] == 1 and q["boundary_triangles"] == 4 and q["euler"] == 2
    assert q["min_dihedral_histogram"] == [0] * 7 + [1] + [0] * 10
    mirrored = isotet.quality(p, t[:, [1, 0, 2, 3]])
    assert mirrored["n_inverted"] == 1 and mirrored["MiDA"] == pytest.approx(mida, abs=1e-9)
    flat = isotet.quality(np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)], float), [[0, 1, 2, 3]])
    assert flat["MaAR"] == math.inf and flat["n_inverted"] == 1


def test_quality_equals_the_quality_report_tool():
    # The same figures as `quality-report --json` (the tool's own reader; meshio reads the file here).
    tool = os.environ.get("ISOTET_QUALITY_REPORT")  # set by ctest's python:pytest
    if not tool:
        pytest.skip("ISOTET_QUALITY_REPORT (path of the quality-report tool) not set: run through ctest")
    meshio = pytest.importorskip("meshio")
    sample = os.path.join(os.path.dirname(__file__), "..", "..", "samples", "meshes", "bcc_block.vtk")
    out = subprocess.run([tool, "--json", "-q", sample], capture_output=True, text=True, timeout=60, check=True)
    expected = json.loads(out.stdout)
    expected.pop("file")
    m = meshio.read(sample)
    assert isotet.quality(m.points, m.cells_dict["tetra"]) == expected
    assert expected["MaDA"] == 90 and expected["n_tets"] == 216


def test_meshio_reads_back_vtu_and_msh(sphere, tmp_path):
    meshio = pytest.importorskip("meshio")  # python3-meshio: in ./run's package list, so never skipped there
    mesh, _ = sphere
    m = meshio.Mesh(mesh.points, [("tetra", mesh.tets)], cell_data={"region": [mesh.labels]})
    for name in ("sphere.vtu", "sphere.msh"):
        path = tmp_path / name
        m.write(path)
        back = meshio.read(path)
        np.testing.assert_array_equal(back.points, mesh.points)
        np.testing.assert_array_equal(back.cells_dict["tetra"], mesh.tets)
    back = meshio.read(tmp_path / "sphere.vtu")
    np.testing.assert_array_equal(back.cell_data["region"][0], mesh.labels)
    back = meshio.read(tmp_path / "sphere.msh")
    assert len(mesh.to_meshio().cells_dict["tetra"]) == len(mesh.tets)


SMALL = np.zeros((8, 8, 8), dtype=np.uint8)
SMALL[2:6, 2:6, 2:6] = 1
PTS, TET = regular_tet()
ICO_V, ICO_F = icosphere(1)
_I, _J, _K = np.mgrid[:14, :14, :14]
SMALL_SPHERE = (_I - 6.6) ** 2 + (_J - 6.3) ** 2 + (_K - 6.8) ** 2 < 4.7 ** 2


@pytest.mark.parametrize("call, message", [
    (lambda: isotet.mesh_volume(np.zeros((4, 4), np.uint8)), "array: expected a 3-D array"),
    (lambda: isotet.mesh_volume(SMALL.astype(np.complex64)), "array: dtype complex64"),
    (lambda: isotet.mesh_volume(SMALL.astype(np.float16)), "array: dtype float16"),
    (lambda: isotet.mesh_volume(SMALL.astype(float)), "array: a float array is read as a signed distance map"),
    (lambda: isotet.mesh_volume(np.zeros((8, 8, 8), np.uint8)), "array"),
    (lambda: isotet.mesh_volume(np.zeros((8, 0, 8), np.uint8)), "array: axis 1 is empty"),
    (lambda: isotet.mesh_volume(SMALL, spacing=(1, float("nan"), 1)), "spacing: not finite"),
    (lambda: isotet.mesh_volume(SMALL, spacing=(1, 0, 1)), "spacing: must be > 0"),
    (lambda: isotet.mesh_volume(SMALL, spacing=(1, 1)), "spacing: expected shape (3,)"),
    (lambda: isotet.mesh_volume(SMALL, origin=(0, "a", 0)), "origin: not numbers"),
    (lambda: isotet.mesh_volume(SMALL, direction=[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]), "direction: not orthonormal"),
    (lambda: isotet.mesh_volume(SMALL, direction=np.eye(3) * 2), "direction: not orthonormal"),
    (lambda: isotet.mesh_volume(SMALL, affine=[[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
     "affine: the 3x3 part is not orthogonal"),
    (lambda: isotet.mesh_volume(SMALL, affine=np.eye(4), spacing=(1, 1, 1)), "affine: give affine or"),
    (lambda: isotet.mesh_volume(SMALL, affine=np.eye(3)), "affine: expected a 4x4"),
    (lambda: isotet.mesh_volume(SMALL, label=1, threshold=0.5), "threshold: give a threshold or label"),
    (lambda: isotet.mesh_volume(SMALL, labels=[7, 8]), "labels: none of the given labels"),
    (lambda: isotet.mesh_volume(SMALL, labels=3), "labels: expected a list"),
    (lambda: isotet.mesh_volume(SMALL, label=7), "array"),
    (lambda: isotet.mesh_volume(SMALL, measure="eigen"), "measure: unknown quality measure 'eigen'"),
    (lambda: isotet.mesh_volume(SMALL, tets=-5), "tets: must be >= 0"),
    (lambda: isotet.mesh_volume(SMALL, gamma=0), "gamma: must be > 0"),
    (lambda: isotet.mesh_volume(SMALL, levels=-1), "levels: must be in 0..8"),
    (lambda: isotet.mesh_surface(ICO_V, np.zeros((0, 3), np.int64)), "faces: no faces"),
    (lambda: isotet.mesh_surface(ICO_V, ICO_F + 1), "faces: index 42 in row"),
    (lambda: isotet.mesh_surface(ICO_V, -ICO_F), "faces: index -"),
    (lambda: isotet.mesh_surface(ICO_V, ICO_F.astype(float)), "faces: dtype float64 is not an integer type"),
    (lambda: isotet.mesh_surface(ICO_V[:, :2], ICO_F), "vertices: expected an (N, 3) array"),
    (lambda: isotet.mesh_surface(np.vstack([ICO_V[:3], [[0, np.nan, 0]], ICO_V[4:]]), ICO_F), "vertices: row 3 is NaN"),
    (lambda: isotet.mesh_surface(ICO_V, ICO_F, resolution=3), "resolution: must be in 8..4096"),
    (lambda: isotet.sdm_from_surface(ICO_V, ICO_F, voxel_size=-1.0), "voxel_size: must be >= 0"),
    (lambda: isotet.sdm_from_volume(SMALL.astype(float)), "array: a float volume needs threshold"),
    (lambda: isotet.quality(PTS, TET + 1), "tets: index 4 in row 0 is out of range for 4 vertices"),
    (lambda: isotet.quality(PTS, [[0, 0, 1, 2]]), "tets"),
    (lambda: isotet.quality(PTS, np.zeros((0, 4), np.int64)), "tets: no tets"),
    (lambda: isotet.quality(PTS[:, :2], TET), "points: expected an (N, 3) array"),
    (lambda: isotet.quality(PTS, TET, bins=0), "bins: must be in 1..1800"),
    (lambda: isotet.quality([[0, 0], [1]], TET), "points: not an array"),
])
def test_bad_input_raises_value_error_naming_the_argument(call, message):
    with pytest.raises(ValueError) as error:
        call()
    assert str(error.value).startswith(message), str(error.value)


def test_huge_requests_raise_memory_error_before_allocating(monkeypatch):
    monkeypatch.setenv("ISOTET_MEMORY_LIMIT", "2G")
    start = time.monotonic()
    huge = np.broadcast_to(np.uint8(1), (2048, 2048, 2048))  # 8.6e9 samples, no memory of its own
    with pytest.raises(MemoryError, match=r"array: the volume \(8589934592 samples as float64\) would need 64.0 GiB"):
        isotet.mesh_volume(huge, tets=1000)
    with pytest.raises(MemoryError, match="GiB"):
        isotet.sdm_from_surface(ICO_V, ICO_F, voxel_size=1e-3)
    assert time.monotonic() - start < 1.0


@pytest.mark.parametrize("kind, python_type", [("input", ValueError), ("format", ValueError), ("io", OSError),
                                               ("numerical", RuntimeError), ("resource", MemoryError)])
def test_library_errors_become_python_exceptions_with_the_same_message(kind, python_type):
    with pytest.raises(python_type) as error:
        isotet._isotet._throw_for_test(kind, "x.nii: the message")
    assert type(error.value) is python_type and str(error.value) == "x.nii: the message"


class Boom(Exception):
    pass


def test_an_exception_in_the_callback_propagates_and_the_module_still_works():
    def fail_at(prefix):
        def callback(stage, fraction):
            if stage.startswith(prefix):
                raise Boom(stage)
        return callback

    # From the candidate (outside any parallel region) and from sdm_from_mesh's parallel loops.
    with pytest.raises(Boom, match="candidate: "):
        isotet.mesh_volume(SMALL, tets=500, progress=fail_at("candidate: "))
    with pytest.raises(Boom, match="distance band"):
        isotet.sdm_from_surface(ICO_V, ICO_F, resolution=16, progress=fail_at("distance band"))
    with pytest.raises(TypeError):
        isotet.sdm_from_surface(ICO_V, ICO_F, resolution=16, progress=lambda: None)  # wrong signature
    assert isotet.mesh_volume(SMALL, tets=500).quality["n_inverted"] == 0


def test_callback_exception_inside_a_parallel_region_of_two_threads(tmp_path):
    script = ("import isotet, numpy as np, sys\n"
              "sys.path.insert(0, %r)\n"
              "from test_isotet import ICO_V, ICO_F, SMALL_SPHERE\n"
              "def cb(stage, fraction):\n"
              "    if stage in ('distance band', 'sign'): raise KeyError(stage)\n"
              "try:\n"
              "    isotet.sdm_from_surface(ICO_V, ICO_F, resolution=32, progress=cb)\n"
              "except KeyError as e:\n"
              "    print('raised', e)\n"
              "m = isotet.mesh_volume(SMALL_SPHERE, tets=800)\n"
              "np.save(sys.argv[1], m.points)\n") % os.path.dirname(__file__)
    env = dict(os.environ, OMP_NUM_THREADS="2", OMP_WAIT_POLICY="PASSIVE",  # no spinning on a busy machine
               PYTHONPATH=os.path.dirname(os.path.dirname(os.path.abspath(isotet.__file__))))
    points = tmp_path / "points.npy"
    out = subprocess.run([sys.executable, "-c", script, str(points)], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("raised 'distance band'"), out.stdout
    # And the same mesh with 2 threads there as with this process's threads (1 under ctest).
    np.testing.assert_array_equal(np.load(points), isotet.mesh_volume(SMALL_SPHERE, tets=800).points)


def test_ctrl_c_interrupts_a_long_call():
    # This call takes ~8 s on one core (compression ~7 s, reporting progress once per round);
    # SIGINT after 0.5 s must end it within a round, not when it returns.
    v, f = icosphere(3)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            isotet.mesh_surface(v, f, tets=40000, resolution=96)
    finally:
        timer.cancel()
    assert time.monotonic() - start < 4.0


def test_the_readme_example_runs_as_written(tmp_path):
    readme = open(os.path.join(os.path.dirname(__file__), "..", "..", "README.md"), encoding="utf-8").read()
    start = readme.index("```python\n") + len("```python\n")
    code = readme[start:readme.index("```", start)]
    assert code.startswith("import numpy as np, isotet") and len(code.strip().splitlines()) <= 6
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(os.path.abspath(isotet.__file__))))
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    mida, inverted = out.stdout.split()[:2]
    assert float(mida) > 20.0 and inverted == "0"
    import meshio
    assert len(meshio.read(tmp_path / "sphere.vtu").cells_dict["tetra"]) > 1000
