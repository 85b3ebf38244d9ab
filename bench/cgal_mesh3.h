// CGAL Mesh_3 as the benchmarks' side-by-side peer (issues 6 and 7). Bench-only: compiled into
// the isotet_cgal_bench library only when CGAL (Debian libcgal-dev, 5.x, header-only) is found;
// bench/CMakeLists.txt then defines ISOTET_HAVE_CGAL for the benches that link it.
//
// Method.
//  - Surface input (the dragon, the torus): CGAL::Polyhedral_mesh_domain_3 over a CGAL
//    Surface_mesh built from a closed, oriented, self-intersection-free triangle surface. The
//    benches pass the zero iso-surface of our SDM (lib/numerics/marching_cubes.h, marching tetrahedra —
//    watertight by construction), not the raw scan: dragon_vrip_res3.ply has 2094 non-manifold
//    edges and 1254 duplicate faces (../shared/data/SOURCES.md), so CGAL's inside test (ray
//    parity on the AABB tree) is ill-defined on it and Surface_mesh refuses it; the iso-surface
//    is also exactly the surface our meshes are measured against.
//  - Mask input (the brain, CT): CGAL::Labeled_mesh_domain_3::create_labeled_image_mesh_domain
//    on a CGAL::Image_3 (uint8, 1 = object, 0 = outside) filled from our Volume, with a weights
//    image (CGAL's Stalling et al. smoothing of the staircase, `weights` parameter) computed here
//    exactly as CGAL::Mesh_3::generate_label_weights does — max over the labels of the label
//    indicator (0/255) blurred by a Gaussian of σ = `weights_sigma` voxels — because CGAL's own
//    function needs ITK, which Debian's libcgal-dev does not pull in. `weights_sigma` = 0 turns
//    the weights off (plain labeled image: staircase boundary).
//    The image is meshed in the grid's index frame scaled by the spacing; vertices are then
//    mapped by grid.origin + grid.directions·p, so oblique / flipped grids come out in world units.
//  - Label volume input (issue 18's peer, cgal_mesh_labels): the same domain on the volume's own
//    labels (uint8 when every label is ≤ 255, else uint16; 0 = outside, CGAL's value_outside and
//    null subdomain index), subdomain index = label. The weights are generate_label_weights' over
//    every label present, 0 included: max over the labels of the label's 0/255 indicator blurred by
//    the same Gaussian (each blur computed on the label's box + 3σ, which gives the whole-volume
//    blur exactly: beyond it the indicator is 0), rounded to uint8 once at the end (CGAL rounds
//    each blurred indicator to uint8 before the max: at most 1/255 apart). With two labels this is
//    max(b, 255 − b), the mask case above. Same world mapping, with the image padded by one voxel
//    of 0 on every side (its origin one voxel back): CGAL's image domain is empty beyond the
//    outermost sample centres, so a label cut by the volume's border would end half a voxel short
//    of the voxels it counts (unpadded, every organ of the 20-slice example_seg_dicom slab loses one
//    slice, −5 %); padded, the interpolated label changes half-way to the pad, at the voxels' outer
//    faces, as it does between two labels inside. The refinement starts from CGAL's
//    initialize_triangulation_from_labeled_image (a seed per connected component of every label, as
//    in CGAL's example mesh_3D_image_with_image_initialization.cpp) and refine_mesh_3, unless
//    image_initialization is off: make_mesh_3's random initial points missed two labels of ~10K
//    voxels each (the arms) on example_seg_dicom.
//  - Surface input with protect_features (issue 17's peer): CGAL::Polyhedral_mesh_domain_with_features_3
//    over the same Surface_mesh, its sharp edges found by detect_features(feature_angle) (CGAL's
//    convention: degrees of normal deviation, 60 by default — the same as our feature_curves) and
//    protected by balls (edge_size = s added to the criteria below), the complex keeping its
//    corners and curves (Mesh_complex_3_in_triangulation_3 with Corner_index, Curve_index).
//  - Criteria (Mesh_criteria_3): facet_angle, facet_size = s, facet_distance =
//    facet_distance_ratio·s, cell_radius_edge_ratio, cell_size = s, one size parameter s (world
//    units). With target_tets = N the size s is searched: a first guess from the domain volume
//    V (N ≈ 5·V/s³, measured on the dragon and the brain at 20-30K tets; or first_size), then up to
//    size_trials refinements, rescaling s by (T/N)^(1/e), e = 2.5 first then the log-log slope
//    of the last two trials (clamped 1..3.5),
//    until within ±size_tolerance; the trial closest to N is kept. Trials refine only (no
//    optimisation); the kept one is then optimised in place by CGAL::perturb_mesh_3 and
//    CGAL::exude_mesh_3 — which is what make_mesh_3 with perturb + exude does after refinement.
//  - Output: the cells in the complex as a TetMesh, vertices numbered in first-use order, each tet
//    positively oriented (det[v1−v0, v2−v0, v3−v0] > 0; swapped if CGAL's orientation flipped
//    through a mirrored grid), tet_labels = CGAL subdomain index.
// Sequential CGAL (Sequential_tag): Mesh_3's parallel mode is not deterministic. Times are wall
// clock (steady_clock) and process CPU (std::clock) of the final mesh's refine + perturb + exude;
// the search trials' time is reported separately.
// Throws InputError for an empty surface / volume, bad options or a domain with no cells.
#pragma once
#include <cstddef>
#include <optional>
#include <string>

#include "lib/core/progress.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"

namespace isotet::bench {

struct CgalMeshOptions {
  std::size_t target_tets = 0;        ///< search the size to get about this many tets; 0 = use `size`
  double size = 0.0;                  ///< facet_size = cell_size, world units (used when target_tets = 0), > 0
  int size_trials = 4;                ///< refinements at most in the search, ≥ 1
  double first_size = 0.0;            ///< the search's first s, world units; 0 = from the domain volume (N ≈ 5·V/s³)
  double size_tolerance = 0.15;       ///< accept a trial within this relative distance of target_tets
  double facet_angle = 25.0;          ///< degrees (CGAL's usual 25–30)
  double facet_distance_ratio = 0.1;  ///< facet_distance = this · size
  double cell_radius_edge_ratio = 3.0;///< CGAL's usual 3 (2 is the lower limit of its guarantee)
  bool perturb = true;                ///< CGAL::perturb_mesh_3 after refinement
  double perturb_time_limit = 0.0;    ///< seconds, 0 = none (CGAL's default)
  double perturb_sliver_bound = 0.0;  ///< degrees, 0 = as far as it can (CGAL's default)
  bool exude = true;                  ///< CGAL::exude_mesh_3 after perturb
  double exude_time_limit = 0.0;      ///< seconds, 0 = none (CGAL's default)
  double exude_sliver_bound = 0.0;    ///< degrees, 0 = as far as it can (CGAL's default)
  bool protect_features = false;      ///< surface input: detect_features + edge_size = s (sharp edges kept)
  double feature_angle = 60.0;        ///< degrees of normal deviation for detect_features, in (0, 180)
  // Mask input:
  std::optional<double> label;        ///< object = voxels equal to this value
  std::optional<double> threshold;    ///< object = voxels ≥ this value; neither: non-zero voxels
  double weights_sigma = 1.0;         ///< Gaussian σ of the label weights, voxels; 0 = no weights
  /// cgal_mesh_labels: start each refinement from one seed per connected component of every label
  /// (CGAL's initialize_triangulation_from_labeled_image; it prints to stdout) instead of
  /// make_mesh_3's random initial points, which can miss a component.
  bool image_initialization = true;
  std::string name = "input";         ///< starts error messages
  LogFn log;                          ///< one line per trial / step; null = silent
};

struct CgalMeshResult {
  TetMesh mesh;                  ///< #V×3 world units, #T×4 positively oriented
  double size = 0.0;             ///< the size parameter s used, world units
  int trials = 0;                ///< refinements run (the search)
  double refine_seconds = 0, perturb_seconds = 0, exude_seconds = 0;  ///< wall, the kept mesh
  double seconds = 0;            ///< refine + perturb + exude, wall
  double cpu_seconds = 0;        ///< the same, process CPU time
  double search_seconds = 0;     ///< wall of all trials that were not kept
  double domain_seconds = 0;     ///< wall of building the domain (label image, weights, Labeled_mesh_domain_3); cgal_mesh_labels only
  std::string criteria;          ///< the options as one line, for the tables
};

/// Polyhedral_mesh_domain_3 over `surface` (closed, oriented outward, no self-intersections);
/// Polyhedral_mesh_domain_with_features_3 with options.protect_features.
CgalMeshResult cgal_mesh_surface(const TriMesh& surface, const CgalMeshOptions& options);
/// Labeled-image domain over the object voxels of `volume` (see CgalMeshOptions::label/threshold).
CgalMeshResult cgal_mesh_mask(const Volume& volume, const CgalMeshOptions& options);
/// Labeled-image domain over a label volume (integer values 0..65535, 0 = outside; options.label and
/// threshold are ignored): mesh.tet_labels = the voxels' labels. Throws InputError for a negative,
/// non-integer or too large value, or a volume with no label.
CgalMeshResult cgal_mesh_labels(const Volume& labels, const CgalMeshOptions& options);

/// "CGAL 5.5.1" (the version compiled against).
std::string cgal_version();

}  // namespace isotet::bench
