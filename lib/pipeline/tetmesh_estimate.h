// What a tetmesh request will cost, estimated before any large allocation (one pass over the
// input), so an absurd --tets/--spacing/--resolution is refused at once with the figures.
//  SDM: a surface's grid as sdm_from_mesh builds it (the bounding box at `voxel_size`, or
//  `resolution` cells along the longest axis, chosen from target_tets as tetmesh_pipeline does,
//  plus 16 padding samples a side); a volume's own grid.
//  Inside volume V: a closed surface's enclosed volume (divergence theorem, |Σ det(a,b,c)|/6); a
//  mask's object voxels (label / threshold as volume_is_mask, else non-zero) or an SDM's Φ < 0
//  samples, times the voxel volume.
//  Candidate tets: target_tets when given; else 12·V/h_f³ (tetmesh_pipeline.h's first guess, a full
//  lattice at the finest spacing h_f = h/2^levels, an upper bound), with h = `spacing` or
//  candidate_bcc's default 2^levels·2·voxel.
//  Supported tets: 12·V/(voxel/2)³, the finest lattice not finer than half an SDM voxel; a target
//  beyond it asks for detail the SDM does not hold.
//  Memory: SDM samples × kSdmBytesPerSample + candidate tets × kBytesPerTet (the whole chain's
//  peak resident size per tet: tetmesh on samples/dragon at --tets 60000 peaked at 49,056 KiB
//  for 58,785 tets, 854 B/tet; to be moved to docs/decisions.md with its history).
// Inputs world units; outputs counts, bytes, world units. Cost O(#triangles) or O(#voxels).
#pragma once
#include <array>
#include <cstddef>
#include <string>

#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"
#include "lib/pipeline/tetmesh_pipeline.h"

namespace isotet {

struct TetmeshEstimate {
  std::array<double, 3> sdm_size{};  ///< samples along each axis of the SDM
  double sdm_samples = 0;            ///< their product
  double voxel = 0;                  ///< the SDM's smallest spacing, world units
  int resolution = 0;                ///< surface input: SDM cells along the longest axis (0 for a volume)
  double inside_volume = 0;          ///< world units³
  double candidate_tets = 0;         ///< expected tets of the candidate (and the result)
  double max_tets = 0;               ///< most tets the SDM's resolution supports (see above)
  double bytes = 0;                  ///< estimated peak memory of the chain
};

inline constexpr double kSdmBytesPerSample = 24.0;  ///< Φ, closest triangle, sign, B-spline coefficients
inline constexpr double kBytesPerTet = 800.0;       ///< whole-chain peak resident bytes per result tet

TetmeshEstimate estimate_tetmesh(const TriMesh& surface, const TetmeshOptions& options);
TetmeshEstimate estimate_tetmesh(const Volume& volume, const TetmeshOptions& options);

/// Throws ResourceError "<name>: this request needs about N GiB (M tets, SDM a×b×c), more than the
/// L GiB allowed (ISOTET_MEMORY_LIMIT)" when estimate.bytes exceeds memory_limit_bytes(), and
/// InputError "<name>: --tets N is more than the SDM (… voxel v) supports: at most about M …" when
/// options.target_tets > estimate.max_tets.
void check_tetmesh_estimate(const TetmeshEstimate& estimate, const TetmeshOptions& options);

}  // namespace isotet
