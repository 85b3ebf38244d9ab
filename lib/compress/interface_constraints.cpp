#include "lib/compress/interface_constraints.h"

#include <Eigen/QR>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "lib/core/error.h"

namespace isotet {

namespace {


// Per vertex: the regions (field indices) of its tets, ascending, and whether it is on the outer boundary.
struct VertexRegions {
  std::vector<std::array<int, 4>> regions;  // first `count` used (more than 4 regions: the first 4)
  std::vector<signed char> count;
  std::vector<char> outer;
};

struct State {
  std::shared_ptr<const LabelFields> fields;
  VertexRegions vr;
};

// f(x) and its Jacobian rows for vertex v's equations; returns the number of rows (≤ 4).
int equations(const State& s, int v, const Eigen::Vector3d& p, Eigen::Vector4d& f, Eigen::Matrix<double, 4, 3>& J) {
  const auto& r = s.vr.regions[std::size_t(v)];
  const int n = s.vr.count[std::size_t(v)];
  Eigen::Vector3d g0, g;
  const double phi0 = s.fields->value_and_gradient(r[0], p, g0);
  int rows = 0;
  for (int k = 1; k < n && rows < 4; ++k, ++rows) {
    const double phi = s.fields->value_and_gradient(r[std::size_t(k)], p, g);
    f[rows] = phi0 - phi;
    J.row(rows) = (g0 - g).transpose();
  }
  if (s.vr.outer[std::size_t(v)] && rows < 4) {
    f[rows] = phi0;
    J.row(rows) = g0.transpose();
    ++rows;
  }
  return rows;
}

}  // namespace

std::shared_ptr<const BoundaryConstraints> interface_constraints(std::shared_ptr<const LabelFields> fields,
                                                                 const LogFn& log,
                                                                 std::shared_ptr<InterfaceClassification> counts) {
  if (!fields) throw InputError("interface constraints: no label fields");
  auto state = std::make_shared<State>();
  state->fields = std::move(fields);
  auto c = std::make_shared<BoundaryConstraints>();
  c->interior_vertices = true;
  c->classify = [state, log, counts](const TetMesh& mesh) {
    if (mesh.tet_labels.size() != mesh.tets.size())
      throw InputError("interface constraints: the mesh needs one label per tet (the candidate's regions)");
    const std::size_t nv = mesh.vertices.size();
    VertexRegions& vr = state->vr;
    vr.regions.assign(nv, {-1, -1, -1, -1});
    vr.count.assign(nv, 0);
    vr.outer.assign(nv, 0);
    for (const auto& face : boundary_faces(mesh))
      for (int v : face) vr.outer[std::size_t(v)] = 1;
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
      const int region = state->fields->region_of_label(mesh.tet_labels[t]);
      if (region < 0)
        throw InputError("interface constraints: tet " + std::to_string(t) + " has label " +
                         std::to_string(mesh.tet_labels[t]) + ", which no field has");
      for (int v : mesh.tets[t]) {
        auto& r = vr.regions[std::size_t(v)];
        signed char& n = vr.count[std::size_t(v)];
        if (std::find(r.begin(), r.begin() + n, region) != r.begin() + n || n == 4) continue;
        r[std::size_t(n++)] = region;
        std::sort(r.begin(), r.begin() + n);
      }
    }
    std::vector<signed char> constrained(nv, 0);
    InterfaceClassification k;
    for (std::size_t v = 0; v < nv; ++v) {
      const int n = vr.count[v];
      if (n < 2) continue;
      constrained[v] = 1;
      if (n == 2 && !vr.outer[v]) ++k.interface_vertices;
      else ++k.junction_vertices;
    }
    if (counts) *counts = k;
    log_line(log, "interfaces: " + std::to_string(k.interface_vertices) + " interface and " +
                      std::to_string(k.junction_vertices) + " junction vertices constrained");
    return constrained;
  };
  // Held where the solves left them: snapping them onto their interfaces (step 2 of compress)
  // crushed the tets around junctions (docs/decisions.md#labels-no-snap).
  c->project = [](int, const Eigen::Vector3d& p) -> Eigen::Vector3d { return p; };
  c->residual = [state](int v, const Eigen::Vector3d& p, Eigen::Vector3d& gradient) -> double {
    Eigen::Vector4d f;
    Eigen::Matrix<double, 4, 3> J;
    const int rows = equations(*state, v, p, f, J);
    double sum = 0.0;
    gradient.setZero();
    for (int r = 0; r < rows; ++r) {
      sum += f[r] * f[r];
      gradient += 2.0 * f[r] * J.row(r).transpose();
    }
    return sum;
  };
  // Step 4 moves a constrained vertex along its interface or junction curve at its present offsets
  // f(from) (so its distance from them never grows): Gauss–Newton steps from `to` onto f = f(from)
  // with the minimum-norm correction, which is 0 along the level sets; a junction point (3
  // independent equations) goes back to `from`.
  const double tolerance = 1e-6 * state->fields->min_spacing();
  c->slide = [state, tolerance](int v, const Eigen::Vector3d& from, Eigen::Vector3d& to) -> bool {
    Eigen::Vector4d f0 = Eigen::Vector4d::Zero(), f = Eigen::Vector4d::Zero();
    Eigen::Matrix<double, 4, 3> J = Eigen::Matrix<double, 4, 3>::Zero();
    const int rows = equations(*state, v, from, f0, J);
    if (rows == 0) return true;
    // Rows past `rows` stay 0 in f − f0 and J: the solve sees only the vertex's equations.
    for (int iteration = 0;; ++iteration) {
      f.setZero();
      J.setZero();
      equations(*state, v, to, f, J);
      const Eigen::Vector4d d = f - f0;
      if (!d.allFinite() || !J.allFinite()) return false;
      if (d.norm() <= tolerance) return true;
      if (iteration == 8) return false;
      to -= J.completeOrthogonalDecomposition().solve(d);
    }
  };
  return c;
}

}  // namespace isotet
