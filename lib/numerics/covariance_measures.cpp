#include "lib/numerics/covariance_measures.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "lib/core/error.h"

namespace isotet {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// What every measure needs: centred corners X (3×4), Σ = X Xᵀ, D = 6·signed volume and ∂D/∂V.
struct TetCovariance {
  TetCorners centred;
  Eigen::Matrix3d sigma;
  double six_volume = 0.0;
  double p = 0.0;  // det Σ = D²/4
};

TetCovariance covariance_of(const TetCorners& v) {
  TetCovariance c;
  const Eigen::Vector3d centroid = v.rowwise().mean();
  c.centred = v.colwise() - centroid;
  c.sigma = c.centred * c.centred.transpose();
  const Eigen::Vector3d e1 = v.col(1) - v.col(0), e2 = v.col(2) - v.col(0), e3 = v.col(3) - v.col(0);
  c.six_volume = e1.dot(e2.cross(e3));
  c.p = 0.25 * c.six_volume * c.six_volume;
  return c;
}

// Eigen-decomposition of Σ scaled to trace 3 (Σ' = Σ / t, t = trΣ/3), so eigenvalues are O(1)
// whatever the tet's size. The smallest eigenvalue is recomputed as p'/(λ₁λ₂) from the exact
// determinant, which keeps it accurate for slivers where the solver's absolute error dominates.
struct ScaledSpectrum {
  double t = 0.0;              // trΣ / 3
  Eigen::Vector3d lambda;      // eigenvalues of Σ', ascending, all > 0 when valid
  Eigen::Matrix3d vectors;     // orthonormal eigenvectors (columns)
  bool valid = false;
};

ScaledSpectrum scaled_spectrum(const TetCovariance& c) {
  ScaledSpectrum s;
  s.t = c.sigma.trace() / 3.0;
  if (!(s.t > 0.0) || !std::isfinite(s.t) || !(c.p > 0.0)) return s;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(c.sigma / s.t);
  s.lambda = solver.eigenvalues();
  s.vectors = solver.eigenvectors();
  const double p_scaled = c.p / (s.t * s.t * s.t);
  if (!(s.lambda(1) > 0.0) || !(p_scaled > 0.0) || !std::isfinite(p_scaled)) return s;
  s.lambda(0) = p_scaled / (s.lambda(1) * s.lambda(2));
  s.valid = s.lambda(0) > 0.0 && s.lambda.allFinite();
  return s;
}

// ∂r/∂V = 2 (∂r/∂Σ) X with ∂r/∂Σ = (1/t) R diag(g') Rᵀ for a spectral gradient g' w.r.t. Σ'.
void spectral_gradient(const ScaledSpectrum& s, const Eigen::Vector3d& g_scaled, const TetCorners& centred,
                       TetCorners& gradient) {
  const Eigen::Matrix3d dr_dsigma = s.vectors * g_scaled.asDiagonal() * s.vectors.transpose();
  gradient.noalias() = (2.0 / s.t) * dr_dsigma * centred;
}

}  // namespace

const char* covariance_measure_name(CovarianceMeasure measure) {
  switch (measure) {
    case CovarianceMeasure::Eig: return "eig";
    case CovarianceMeasure::Log: return "log";
    case CovarianceMeasure::Tr: return "tr";
  }
  return "unknown";
}

CovarianceMeasure parse_covariance_measure(const std::string& name) {
  if (name == "eig") return CovarianceMeasure::Eig;
  if (name == "log") return CovarianceMeasure::Log;
  if (name == "tr") return CovarianceMeasure::Tr;
  throw InputError("unknown quality measure '" + name + "' (expected eig, log or tr)");
}

namespace {

// r_eig in one pass: the edges' cross products serve both D and ∂D/∂V. With `oriented`, a tet
// with D ≤ 0 (inverted or flat) returns +∞ before any other work (the compression barrier).
double r_eig_pass(const TetCorners& v, TetCorners* gradient, bool oriented) {
  const Eigen::Vector3d e1 = v.col(1) - v.col(0), e2 = v.col(2) - v.col(0), e3 = v.col(3) - v.col(0);
  const Eigen::Vector3d c23 = e2.cross(e3);
  const double six_volume = e1.dot(c23);
  if (oriented && !(six_volume > 0.0)) return kInfinity;
  const double p = 0.25 * six_volume * six_volume;
  if (!(p > 0.0) || !std::isfinite(p)) return kInfinity;
  const Eigen::Vector3d centroid = v.rowwise().mean();
  const TetCorners centred = v.colwise() - centroid;
  const Eigen::Matrix3d sigma = centred * centred.transpose();
  const double s1 = sigma.trace();          // Σλ
  const double s2 = sigma.squaredNorm();    // Σλ² = ‖Σ‖_F²
  const double a = 1.0 / std::cbrt(p);      // p^{-1/3}
  const double a2 = a * a;                  // p^{-2/3}
  const double value = 0.25 * (3.0 + s2 * a2 - 2.0 * s1 * a);
  if (!std::isfinite(value)) return kInfinity;
  if (gradient) {
    // ∂/∂V of ¼(3 + s2 p^{-2/3} − 2 s1 p^{-1/3}) with ∂s1/∂V = 2X, ∂s2/∂V = 4ΣX and
    // ∂p^{k}/∂V = k p^{k} (2/D) ∂D/∂V. This is 2 (∂r/∂Σ) X for
    // ∂r/∂Σ = ½ (p^{-2/3} Σ − p^{-1/3} I + ⅓ (Σλ p^{-1/3} − Σλ² p^{-2/3}) Σ⁻¹), the corrected form.
    const double volume_term = (s1 * a - s2 * a2) / (3.0 * six_volume);
    TetCorners dd;  // ∂D/∂V
    dd.col(1) = c23;
    dd.col(2) = e3.cross(e1);
    dd.col(3) = e1.cross(e2);
    dd.col(0) = -(dd.col(1) + dd.col(2) + dd.col(3));
    gradient->noalias() = a2 * sigma * centred - a * centred;
    gradient->noalias() += volume_term * dd;
  }
  return value;
}

}  // namespace

double r_eig(const TetCorners& corners, TetCorners* gradient) { return r_eig_pass(corners, gradient, false); }

double r_log(const TetCorners& corners, TetCorners* gradient) {
  const TetCovariance c = covariance_of(corners);
  const ScaledSpectrum s = scaled_spectrum(c);
  if (!s.valid) return kInfinity;
  const Eigen::Vector3d logs = s.lambda.array().log();
  const double log_p = logs.sum();
  const double value = 0.25 * (3.0 * logs.squaredNorm() - log_p * log_p);
  if (!std::isfinite(value)) return kInfinity;
  if (gradient) {
    // gᵢ = ½ λᵢ⁻¹ (3 log λᵢ − Σⱼ log λⱼ), in the scaled frame.
    const Eigen::Vector3d g = 0.5 * (3.0 * logs.array() - log_p) / s.lambda.array();
    spectral_gradient(s, g, c.centred, *gradient);
  }
  return value;
}

double r_tr(const TetCorners& corners, TetCorners* gradient) {
  const TetCovariance c = covariance_of(corners);
  const ScaledSpectrum s = scaled_spectrum(c);
  if (!s.valid) return kInfinity;
  // Σ' has trace 3, so its eigenvalues are μᵢ = 3λᵢ / trΣ.
  const Eigen::Vector3d logs = s.lambda.array().log();
  const double value = 0.75 * logs.squaredNorm();
  if (!std::isfinite(value)) return kInfinity;
  if (gradient) {
    // ∂r/∂λₖ = (3/2)(log μₖ / λₖ − Σᵢ log μᵢ / trΣ); in the scaled frame (λ = t μ, trΣ = 3t):
    // g'ₖ = (3/2)(log μₖ / μₖ − Σᵢ log μᵢ / 3).
    const double mean_log = logs.sum() / 3.0;
    const Eigen::Vector3d g = 1.5 * (logs.array() / s.lambda.array() - mean_log);
    spectral_gradient(s, g, c.centred, *gradient);
  }
  return value;
}

void oriented_r_eig_x4(const TetCorners* const corners[4], double value[4], TetCorners* const gradient[4]) {
  // r_eig_pass's arithmetic, lane by lane in arrays of four (structure of arrays), so that the
  // compiler keeps the lanes in vector registers; each lane's value depends on its own tet only.
  constexpr int W = 4;
  double x[4][W], y[4][W], z[4][W];  // [corner][lane]
  for (int l = 0; l < W; ++l)
    for (int c = 0; c < 4; ++c) {
      x[c][l] = (*corners[l])(0, c);
      y[c][l] = (*corners[l])(1, c);
      z[c][l] = (*corners[l])(2, c);
    }
  double e[3][3][W], d[4][3][W], D[W], X[4][3][W], S[6][W], s1[W], s2[W], a[W];
  for (int l = 0; l < W; ++l) {
    for (int k = 0; k < 3; ++k) {
      e[k][0][l] = x[k + 1][l] - x[0][l];
      e[k][1][l] = y[k + 1][l] - y[0][l];
      e[k][2][l] = z[k + 1][l] - z[0][l];
    }
    // ∂D/∂v_c: c23 = e2 × e3, e3 × e1, e1 × e2, and minus their sum for corner 0.
    for (int k = 0; k < 3; ++k) {
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      d[k + 1][0][l] = e[i][1][l] * e[j][2][l] - e[i][2][l] * e[j][1][l];
      d[k + 1][1][l] = e[i][2][l] * e[j][0][l] - e[i][0][l] * e[j][2][l];
      d[k + 1][2][l] = e[i][0][l] * e[j][1][l] - e[i][1][l] * e[j][0][l];
    }
    for (int a_ = 0; a_ < 3; ++a_) d[0][a_][l] = -(d[1][a_][l] + d[2][a_][l] + d[3][a_][l]);
    D[l] = e[0][0][l] * d[1][0][l] + e[0][1][l] * d[1][1][l] + e[0][2][l] * d[1][2][l];
    const double mx = (x[0][l] + x[1][l] + x[2][l] + x[3][l]) / 4.0, my = (y[0][l] + y[1][l] + y[2][l] + y[3][l]) / 4.0,
                 mz = (z[0][l] + z[1][l] + z[2][l] + z[3][l]) / 4.0;
    for (int q = 0; q < 6; ++q) S[q][l] = 0.0;
    for (int c = 0; c < 4; ++c) {
      X[c][0][l] = x[c][l] - mx;
      X[c][1][l] = y[c][l] - my;
      X[c][2][l] = z[c][l] - mz;
      S[0][l] += X[c][0][l] * X[c][0][l];
      S[1][l] += X[c][1][l] * X[c][1][l];
      S[2][l] += X[c][2][l] * X[c][2][l];
      S[3][l] += X[c][0][l] * X[c][1][l];
      S[4][l] += X[c][0][l] * X[c][2][l];
      S[5][l] += X[c][1][l] * X[c][2][l];
    }
    s1[l] = S[0][l] + S[1][l] + S[2][l];
    s2[l] = S[0][l] * S[0][l] + S[1][l] * S[1][l] + S[2][l] * S[2][l] +
            2.0 * (S[3][l] * S[3][l] + S[4][l] * S[4][l] + S[5][l] * S[5][l]);
  }
  for (int l = 0; l < W; ++l) a[l] = 1.0 / std::cbrt(0.25 * D[l] * D[l]);  // p^{-1/3} (scalar: no vector cbrt)
  for (int l = 0; l < W; ++l) {
    const double p = 0.25 * D[l] * D[l];
    const double a2 = a[l] * a[l];
    const double r = 0.25 * (3.0 + s2[l] * a2 - 2.0 * s1[l] * a[l]);
    if (!(D[l] > 0.0) || !(p > 0.0) || !std::isfinite(p) || !std::isfinite(r)) {
      value[l] = kInfinity;
      continue;
    }
    value[l] = r;
    if (!gradient[l]) continue;
    const double volume_term = (s1[l] * a[l] - s2[l] * a2) / (3.0 * D[l]);
    TetCorners& g = *gradient[l];
    for (int c = 0; c < 4; ++c) {
      const double sx = S[0][l] * X[c][0][l] + S[3][l] * X[c][1][l] + S[4][l] * X[c][2][l];
      const double sy = S[3][l] * X[c][0][l] + S[1][l] * X[c][1][l] + S[5][l] * X[c][2][l];
      const double sz = S[4][l] * X[c][0][l] + S[5][l] * X[c][1][l] + S[2][l] * X[c][2][l];
      g(0, c) = a2 * sx - a[l] * X[c][0][l] + volume_term * d[c][0][l];
      g(1, c) = a2 * sy - a[l] * X[c][1][l] + volume_term * d[c][1][l];
      g(2, c) = a2 * sz - a[l] * X[c][2][l] + volume_term * d[c][2][l];
    }
  }
}

double oriented_covariance_measure(CovarianceMeasure measure, const TetCorners& v, TetCorners* gradient) {
  if (measure == CovarianceMeasure::Eig) return r_eig_pass(v, gradient, true);
  const double six_volume = (v.col(1) - v.col(0)).dot((v.col(2) - v.col(0)).cross(v.col(3) - v.col(0)));
  if (!(six_volume > 0.0)) return kInfinity;
  return covariance_measure(measure, v, gradient);
}

double covariance_measure(CovarianceMeasure measure, const TetCorners& corners, TetCorners* gradient) {
  switch (measure) {
    case CovarianceMeasure::Eig: return r_eig(corners, gradient);
    case CovarianceMeasure::Log: return r_log(corners, gradient);
    case CovarianceMeasure::Tr: return r_tr(corners, gradient);
  }
  return kInfinity;
}

}  // namespace isotet
