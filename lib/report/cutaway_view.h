// Cut-away picture of a tet mesh (quality-report --view), like the paper's Figure 4: the tets
// behind a clipping plane, each visible face coloured by its tet's minimum dihedral angle.
// 1. Plane: normal n = ±(axis), through the mesh centroid (mean of the tet centroids) or at a
//    given fraction of the bounding box along the axis. A tet is kept when its centroid c has
//    n·c ≤ n·p (it lies behind the plane); the viewer is on the +n side.
// 2. Faces: the faces of the kept set used by exactly one kept tet (the cut surface plus the rest
//    of the mesh boundary), oriented away from their tet; faces turned away from the viewer are culled.
// 3. Camera: orthographic, looking from e = cos(el)·(cos(az)·n + sin(az)·s) + sin(el)·u, u the up
//    axis made orthogonal to n and s = u × n; the kept part is fitted to the picture with a margin.
// 4. Colour: the tet's min dihedral θ (lib/numerics/tet_measures.h tet_shape, degrees) through
//    quality_colour, red at θ ≤ bad_deg to blue at θ ≥ good_deg (by_region: region_colour of the
//    tet's label's rank among the labels present, a legend of swatches instead); boundary faces faded toward
//    grey by surface_fade (the cut's and bad tets' faces are not). Flat shading: colour × (ambient +
//    diffuse·max(0, normal·light)), a fixed light above-left of the viewer. Every triangle edge is a
//    thin dark line (by pixel distance to the edge, so hidden edges never show). A colour bar with
//    degree labels at the right, the optional title at the top left.
// 5. Raster (render_cutaway): z-buffer at `supersample`× the resolution, box-filtered down to
//    width × height. A sample belongs to the nearest face, ties to the lower face index, so the
//    picture is bit-identical for any drawing order and thread count. SVG (cutaway_svg): the same
//    faces as polygons, farthest centroid first, only those owning a z-buffer sample.
// Inputs: mesh.vertices (#V, world units), mesh.tets (#T × 4). Precondition: mesh.validate() passes.
// Output: an RGB image (CutawayImage), an SVG document or PNG bytes.
// Throws InputError if the mesh has no tets, an option is out of range (message names the option)
// or by_region is asked of a mesh without one label per tet;
// ResourceError if the supersampled buffers would exceed the memory limit.
// Cost: O(#T log #T) for the exposed faces (sorted); time and memory O(width·height·supersample²)
// for the raster.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lib/core/progress.h"
#include "lib/core/tet_mesh.h"

namespace isotet {

struct CutawayViewOptions {
  int axis = 0;        ///< plane normal: 0 = x, 1 = y, 2 = z
  bool flip = false;   ///< normal −axis instead of +axis (keep the other half)
  /// Plane position as a fraction in [0, 1] of the bounding box along the axis (0 = min, 1 = max,
  /// measured along +axis); NaN = through the centroid of the tet centroids.
  double offset = std::numeric_limits<double>::quiet_NaN();
  /// World axis pointing up in the picture (0, 1, 2), or −1: y, or z when the plane normal is y.
  int up_axis = -1;
  double azimuth_deg = 35;    ///< rotation of the view about the up axis, away from the plane normal
  double elevation_deg = 25;  ///< view from above (degrees, in [−89, 89])
  int width = 1200, height = 900;  ///< pixels, each in 64..8192
  int supersample = 3;             ///< samples per pixel along x and y, 1..4
  double bad_deg = 10;   ///< min dihedral (degrees) at or below which a tet is pure red
  double good_deg = 60;  ///< min dihedral at or above which a tet is pure blue; > bad_deg
  /// Faces on the mesh's own boundary (not on the cut) are blended this fraction toward light grey
  /// (236, 236, 236) before shading, so the cut stands out; 0 = coloured like the cut. Faces of bad
  /// tets (min dihedral ≤ bad_deg) are never faded.
  double surface_fade = 0.5;
  double edge_width_px = 1.0;  ///< width of the drawn tet edges in output pixels, 0 = none
  std::string title;           ///< drawn top left, '\n' separates lines; empty = none
  /// Colour by region (mesh.tet_labels, one per tet: a multi-label mesh) instead of by quality.
  bool by_region = false;
  ProgressFn progress;         ///< stages "view-faces", "view-raster"; null = silent
};

/// RGB picture, rows top to bottom, 3 bytes per pixel.
struct CutawayImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< width · height · 3
  Eigen::Vector3d plane_point = Eigen::Vector3d::Zero();   ///< world units
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitX();  ///< unit, toward the viewer
  std::size_t kept_tets = 0;      ///< tets behind the plane
  std::size_t exposed_faces = 0;  ///< faces of the kept set used by one kept tet
  std::size_t drawn_faces = 0;    ///< exposed faces facing the viewer that own at least one sample
  std::size_t bad_tets = 0;       ///< kept tets with min dihedral ≤ bad_deg
};

/// Colour of the region of rank `rank` (0, 1, ...: its label's place among the sorted labels
/// present): 20 distinct colours, repeating.
std::array<std::uint8_t, 3> region_colour(std::size_t rank);

/// The picture (method above). Deterministic: bit-identical for any OpenMP thread count.
CutawayImage render_cutaway(const TetMesh& mesh, const CutawayViewOptions& options = {});

/// The same view as a self-contained SVG document (polygons, colour bar as a gradient, text).
/// `stats`, when given, receives the plane and counts (its rgb stays empty).
std::string cutaway_svg(const TetMesh& mesh, const CutawayViewOptions& options = {}, CutawayImage* stats = nullptr);

/// PNG file bytes of the picture (8-bit RGB, stb_image_write, deterministic: the smaller of stb's
/// per-row filter choice and no filter). Not thread-safe (stb keeps its settings in globals).
std::vector<std::uint8_t> encode_png(const CutawayImage& image);

/// Colour of a tet with min dihedral angle `deg`: piecewise linear over t = (deg − bad) / (good − bad)
/// clamped to [0, 1], through red (t = 0) (215, 40, 40), orange (0.25) (245, 140, 40), yellow (0.5)
/// (240, 215, 60), green (0.75) (100, 190, 90), blue (1) (60, 120, 210). Rounded to nearest.
std::array<std::uint8_t, 3> quality_colour(double deg, double bad_deg = 10, double good_deg = 60);

/// Parses "x", "-y", "z:0.3" (axis, optional leading '-' for flip, optional ":fraction" in [0, 1])
/// into options.axis / flip / offset. Throws InputError "--view-plane: ..." on anything else.
void parse_view_plane(const std::string& text, CutawayViewOptions& options);

/// Parses "WxH" (e.g. "1200x900") into options.width / height. Throws InputError "--view-size: ...".
void parse_view_size(const std::string& text, CutawayViewOptions& options);

}  // namespace isotet
