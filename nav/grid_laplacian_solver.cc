#include "nav/grid_laplacian_solver.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace fbn::nav {
namespace {

// The coarse operator of aggregation is scaled by this factor (see the header).
constexpr double kCoarseOperatorScale = 0.5;

double Dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

struct Level {
  GridLaplacian op;  // faces towards inactive cells and beyond the border zeroed
  std::vector<double> diagonal;
  std::vector<double> inverse_diagonal;
  std::vector<double> x, b, r;  // work vectors
};

GridLaplacian Coarsen(const GridLaplacian& fine) {
  const int wc = (fine.width + 1) / 2, hc = (fine.height + 1) / 2;
  GridLaplacian c(wc, hc);
  const int w = fine.width;
  for (int y = 0; y < fine.height; ++y) {
    for (int x = 0; x < fine.width; ++x) {
      const int i = y * w + x;
      if (!fine.active[i]) continue;
      const int ci = (y / 2) * wc + x / 2;
      c.active[ci] = 1;
      c.diagonal_extra[ci] += kCoarseOperatorScale * fine.diagonal_extra[i];
      // Faces that cross aggregate boundaries carry over; faces inside an aggregate vanish.
      if (x + 1 < fine.width && (x % 2) == 1 && fine.active[i + 1]) {
        c.weight_x[ci] += kCoarseOperatorScale * fine.weight_x[i];
      }
      if (y + 1 < fine.height && (y % 2) == 1 && fine.active[i + w]) {
        c.weight_y[ci] += kCoarseOperatorScale * fine.weight_y[i];
      }
    }
  }
  return c;
}

std::vector<double> InverseDiagonal(const GridLaplacian& a) {
  const int w = a.width;
  std::vector<double> inv(a.active.size(), 0.0);
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (!a.active[i]) continue;
      double d = a.diagonal_extra[i];
      if (x + 1 < w && a.active[i + 1]) d += a.weight_x[i];
      if (x > 0 && a.active[i - 1]) d += a.weight_x[i - 1];
      if (y + 1 < a.height && a.active[i + w]) d += a.weight_y[i];
      if (y > 0 && a.active[i - w]) d += a.weight_y[i - w];
      inv[i] = d > 0.0 ? 1.0 / d : 0.0;
    }
  }
  return inv;
}

// One Gauss-Seidel pass over the cells of one colour ((x + y) % 2 == colour). Faces towards
// inactive cells and beyond the border have zero weight and inactive cells a zero inverse
// diagonal, so inner rows need no tests: x ± 1 past a row end reads the neighbouring row
// through a zero weight.
void SweepColour(const Level& level, std::vector<double>& x, const std::vector<double>& b,
                 int colour) {
  const GridLaplacian& a = level.op;
  const int w = a.width, h = a.height;
  const double* wx = a.weight_x.data();
  const double* wy = a.weight_y.data();
  const double* inv = level.inverse_diagonal.data();
  double* u = x.data();
  const double* f = b.data();
  for (int yy = 0; yy < h; ++yy) {
    const bool inner = yy > 0 && yy + 1 < h;
    for (int xx = (yy + colour) % 2; xx < w; xx += 2) {
      const int i = yy * w + xx;
      double s = f[i];
      if (inner) {
        s += wx[i] * u[i + 1] + wx[i - 1] * u[i - 1] + wy[i] * u[i + w] + wy[i - w] * u[i - w];
      } else {
        if (xx + 1 < w || yy + 1 < h) s += wx[i] * u[i + 1];
        if (i > 0) s += wx[i - 1] * u[i - 1];
        if (yy + 1 < h) s += wy[i] * u[i + w];
        if (yy > 0) s += wy[i - w] * u[i - w];
      }
      u[i] = s * inv[i];
    }
  }
}

// out = A·u for a level's (zeroed) operator.
void ApplyLevel(const Level& level, const std::vector<double>& x, std::vector<double>& out) {
  const GridLaplacian& a = level.op;
  const int w = a.width, h = a.height;
  const double* wx = a.weight_x.data();
  const double* wy = a.weight_y.data();
  const double* d = level.diagonal.data();
  const double* u = x.data();
  out.resize(x.size());
  double* o = out.data();
  for (int yy = 0; yy < h; ++yy) {
    const bool inner = yy > 0 && yy + 1 < h;
    for (int xx = 0; xx < w; ++xx) {
      const int i = yy * w + xx;
      double s = d[i] * u[i];
      if (inner) {
        s -= wx[i] * u[i + 1] + wx[i - 1] * u[i - 1] + wy[i] * u[i + w] + wy[i - w] * u[i - w];
      } else {
        if (xx + 1 < w || yy + 1 < h) s -= wx[i] * u[i + 1];
        if (i > 0) s -= wx[i - 1] * u[i - 1];
        if (yy + 1 < h) s -= wy[i] * u[i + w];
        if (yy > 0) s -= wy[i - w] * u[i - w];
      }
      o[i] = s;
    }
  }
}

}  // namespace

GridLaplacian::GridLaplacian(int width_cells, int height_cells)
    : width(width_cells),
      height(height_cells),
      active(static_cast<size_t>(width_cells) * height_cells, 0),
      weight_x(active.size(), 0.0),
      weight_y(active.size(), 0.0),
      diagonal_extra(active.size(), 0.0) {}

void GridLaplacian::Apply(const std::vector<double>& u, std::vector<double>& out) const {
  out.assign(active.size(), 0.0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int i = y * width + x;
      if (!active[i]) continue;
      double s = diagonal_extra[i] * u[i];
      if (x + 1 < width && active[i + 1]) s += weight_x[i] * (u[i] - u[i + 1]);
      if (x > 0 && active[i - 1]) s += weight_x[i - 1] * (u[i] - u[i - 1]);
      if (y + 1 < height && active[i + width]) s += weight_y[i] * (u[i] - u[i + width]);
      if (y > 0 && active[i - width]) s += weight_y[i - width] * (u[i] - u[i - width]);
      out[i] = s;
    }
  }
}

namespace {

// Weights towards inactive cells are zeroed so the smoother needs no activity test per face.
GridLaplacian WithInactiveFacesZeroed(GridLaplacian a) {
  const int w = a.width;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (!a.active[i] || x + 1 >= w || !a.active[i + 1]) a.weight_x[i] = 0.0;
      if (!a.active[i] || y + 1 >= a.height || !a.active[i + w]) a.weight_y[i] = 0.0;
    }
  }
  return a;
}

class Multigrid {
 public:
  Multigrid(const GridLaplacian& a, const GridSolverOptions& options) : options_(options) {
    levels_.push_back({WithInactiveFacesZeroed(a), {}, {}, {}, {}, {}});
    for (;;) {
      const GridLaplacian& op = levels_.back().op;
      const long active = std::count(op.active.begin(), op.active.end(), 1);
      if (active <= options.coarsest_cells || (op.width <= 2 && op.height <= 2)) break;
      levels_.push_back({WithInactiveFacesZeroed(Coarsen(op)), {}, {}, {}, {}, {}});
    }
    for (Level& level : levels_) {
      level.inverse_diagonal = InverseDiagonal(level.op);
      level.diagonal.assign(level.inverse_diagonal.size(), 0.0);
      for (size_t i = 0; i < level.diagonal.size(); ++i) {
        if (level.inverse_diagonal[i] > 0.0) level.diagonal[i] = 1.0 / level.inverse_diagonal[i];
      }
      level.x.assign(level.op.active.size(), 0.0);
      level.b.assign(level.op.active.size(), 0.0);
      level.r.assign(level.op.active.size(), 0.0);
    }
    FactorCoarsest();
  }

  const Level& finest() const { return levels_[0]; }

  // z = M⁻¹ r by one V-cycle.
  void Apply(const std::vector<double>& r, std::vector<double>& z) {
    levels_[0].b = r;
    Cycle(0);
    z = levels_[0].x;
  }

 private:
  void FactorCoarsest() {
    const Level& level = levels_.back();
    const GridLaplacian& a = level.op;
    coarse_index_.assign(a.active.size(), -1);
    int n = 0;
    for (size_t i = 0; i < a.active.size(); ++i) {
      if (a.active[i]) coarse_index_[i] = n++;
    }
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
    const int w = a.width;
    for (int y = 0; y < a.height; ++y) {
      for (int x = 0; x < w; ++x) {
        const int i = y * w + x;
        if (!a.active[i]) continue;
        const int k = coarse_index_[i];
        m(k, k) += a.diagonal_extra[i];
        if (x + 1 < w && a.active[i + 1]) {
          const int l = coarse_index_[i + 1];
          m(k, k) += a.weight_x[i];
          m(l, l) += a.weight_x[i];
          m(k, l) -= a.weight_x[i];
          m(l, k) -= a.weight_x[i];
        }
        if (y + 1 < a.height && a.active[i + w]) {
          const int l = coarse_index_[i + w];
          m(k, k) += a.weight_y[i];
          m(l, l) += a.weight_y[i];
          m(k, l) -= a.weight_y[i];
          m(l, k) -= a.weight_y[i];
        }
      }
    }
    coarse_solver_.compute(m);
    coarse_rhs_.resize(n);
  }

  void Cycle(size_t l) {
    Level& level = levels_[l];
    std::fill(level.x.begin(), level.x.end(), 0.0);
    if (l + 1 == levels_.size()) {
      for (size_t i = 0; i < level.b.size(); ++i) {
        if (coarse_index_[i] >= 0) coarse_rhs_[coarse_index_[i]] = level.b[i];
      }
      const Eigen::VectorXd sol = coarse_solver_.solve(coarse_rhs_);
      for (size_t i = 0; i < level.b.size(); ++i) {
        if (coarse_index_[i] >= 0) level.x[i] = sol[coarse_index_[i]];
      }
      return;
    }
    for (int s = 0; s < options_.smoothing_sweeps; ++s) {
      SweepColour(level, level.x, level.b, 0);
      SweepColour(level, level.x, level.b, 1);
    }
    ApplyLevel(level, level.x, level.r);
    Level& coarse = levels_[l + 1];
    std::fill(coarse.b.begin(), coarse.b.end(), 0.0);
    const int w = level.op.width, wc = coarse.op.width;
    for (int y = 0; y < level.op.height; ++y) {
      for (int x = 0; x < w; ++x) {
        const int i = y * w + x;
        coarse.b[(y / 2) * wc + x / 2] += level.b[i] - level.r[i];
      }
    }
    Cycle(l + 1);
    for (int y = 0; y < level.op.height; ++y) {
      for (int x = 0; x < w; ++x) {
        const int i = y * w + x;
        level.x[i] += level.op.active[i] * coarse.x[(y / 2) * wc + x / 2];
      }
    }
    for (int s = 0; s < options_.smoothing_sweeps; ++s) {
      SweepColour(level, level.x, level.b, 1);
      SweepColour(level, level.x, level.b, 0);
    }
  }

  GridSolverOptions options_;
  std::vector<Level> levels_;
  std::vector<int> coarse_index_;
  Eigen::LDLT<Eigen::MatrixXd> coarse_solver_;
  Eigen::VectorXd coarse_rhs_;
};

}  // namespace

GridSolveResult SolveGridLaplacian(const GridLaplacian& a, const std::vector<double>& b,
                                   std::vector<double>& u, const GridSolverOptions& options) {
  const size_t n = a.active.size();
  u.resize(n, 0.0);
  std::vector<double> rhs(b);
  for (size_t i = 0; i < n; ++i) {
    if (!a.active[i]) {
      rhs[i] = 0.0;
      u[i] = 0.0;
    }
  }
  GridSolveResult result;
  const double b_norm = std::sqrt(Dot(rhs, rhs));
  if (b_norm == 0.0) {
    std::fill(u.begin(), u.end(), 0.0);
    result.converged = true;
    return result;
  }
  std::unique_ptr<Multigrid> mg;
  Level jacobi;
  if (options.multigrid) {
    mg = std::make_unique<Multigrid>(a, options);
  } else {
    jacobi.op = WithInactiveFacesZeroed(a);
    jacobi.inverse_diagonal = InverseDiagonal(jacobi.op);
    jacobi.diagonal.assign(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      if (jacobi.inverse_diagonal[i] > 0.0) jacobi.diagonal[i] = 1.0 / jacobi.inverse_diagonal[i];
    }
  }
  const Level& fine = mg ? mg->finest() : jacobi;
  const auto precondition = [&](const std::vector<double>& in, std::vector<double>& out) {
    if (mg) {
      mg->Apply(in, out);
    } else {
      for (size_t i = 0; i < n; ++i) out[i] = jacobi.inverse_diagonal[i] * in[i];
    }
  };
  std::vector<double> r, z(n), p(n), q(n);
  ApplyLevel(fine, u, q);
  r = rhs;
  for (size_t i = 0; i < n; ++i) r[i] -= q[i];

  precondition(r, z);
  p = z;
  double rz = Dot(r, z);
  result.relative_residual = std::sqrt(Dot(r, r)) / b_norm;
  while (result.relative_residual > options.relative_tolerance &&
         result.iterations < options.max_iterations) {
    ApplyLevel(fine, p, q);
    const double alpha = rz / Dot(p, q);
    for (size_t i = 0; i < n; ++i) {
      u[i] += alpha * p[i];
      r[i] -= alpha * q[i];
    }
    ++result.iterations;
    result.relative_residual = std::sqrt(Dot(r, r)) / b_norm;
    precondition(r, z);
    const double rz_next = Dot(r, z);
    const double beta = rz_next / rz;
    rz = rz_next;
    for (size_t i = 0; i < n; ++i) p[i] = z[i] + beta * p[i];
  }
  result.converged = result.relative_residual <= options.relative_tolerance;
  return result;
}

}  // namespace fbn::nav
