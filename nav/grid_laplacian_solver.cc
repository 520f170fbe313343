#include "nav/grid_laplacian_solver.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>

namespace fbn::nav {
namespace {

// The V-cycle's arithmetic (see the header).
using Real = float;

// The coarse operator of aggregation is scaled by this factor (see the header).
constexpr double kCoarseOperatorScale = 0.5;

// Four independent partial sums: a single running sum is bound by the latency of the adds.
double Dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  const size_t n = a.size(), n4 = n - n % 4;
  for (size_t i = 0; i < n4; i += 4) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
  }
  for (size_t i = n4; i < n; ++i) s0 += a[i] * b[i];
  return (s0 + s1) + (s2 + s3);
}

// One level of the hierarchy, stored with a one-cell halo: cell (x, y) at (y + 1)·stride + x + 1,
// stride = width + 2. Every halo entry is zero and stays zero (only real cells are written), and
// faces towards inactive cells and across the border have zero weight, so stencils need no tests.
struct Level {
  int width = 0;
  int height = 0;
  int stride = 0;
  std::vector<std::uint8_t> active;
  std::vector<double> weight_x, weight_y, diagonal_extra;
  std::vector<double> diagonal, inverse_diagonal;  // zero on inactive cells
  // The V-cycle's copies of the operator and its vectors (iterate, right-hand side, residual).
  std::vector<Real> weight_x_v, weight_y_v, diagonal_extra_v, inverse_diagonal_v;
  std::vector<Real> x, b, r;

  int Index(int xx, int yy) const { return (yy + 1) * stride + xx + 1; }
  int First() const { return Index(0, 0); }
  int End() const { return Index(width - 1, height - 1) + 1; }

  // Reallocates (zeroed) only when the size changes.
  void Resize(int w, int h) {
    if (w == width && h == height) return;
    width = w;
    height = h;
    stride = w + 2;
    const size_t n = static_cast<size_t>(w + 2) * static_cast<size_t>(h + 2);
    active.assign(n, 0);
    for (std::vector<double>* v :
         {&weight_x, &weight_y, &diagonal_extra, &diagonal, &inverse_diagonal}) {
      v->assign(n, 0.0);
    }
    for (std::vector<Real>* v :
         {&weight_x_v, &weight_y_v, &diagonal_extra_v, &inverse_diagonal_v, &x, &b, &r}) {
      v->assign(n, Real{0});
    }
  }
};

// The finest level from the caller's operator, faces towards inactive cells zeroed.
void LoadFinest(const GridLaplacian& a, Level& level) {
  const int w = a.width, h = a.height;
  level.Resize(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x, j = level.Index(x, y);
      const bool on = a.active[i] != 0;
      level.active[j] = on;
      level.weight_x[j] = on && x + 1 < w && a.active[i + 1] ? a.weight_x[i] : 0.0;
      level.weight_y[j] = on && y + 1 < h && a.active[i + w] ? a.weight_y[i] : 0.0;
      level.diagonal_extra[j] = on ? a.diagonal_extra[i] : 0.0;
    }
  }
}

// The 2×2 aggregate (xc, yc) holds fine cells f, f + 1, f + s, f + s + 1 (halo where the fine
// grid has odd size: zero, inactive). Faces inside an aggregate vanish; the others carry over.
void Coarsen(const Level& fine, Level& coarse) {
  coarse.Resize((fine.width + 1) / 2, (fine.height + 1) / 2);
  const int s = fine.stride;
  for (int yc = 0; yc < coarse.height; ++yc) {
    for (int xc = 0; xc < coarse.width; ++xc) {
      const int c = coarse.Index(xc, yc), f = fine.Index(2 * xc, 2 * yc);
      coarse.active[c] =
          fine.active[f] | fine.active[f + 1] | fine.active[f + s] | fine.active[f + s + 1];
      coarse.diagonal_extra[c] =
          kCoarseOperatorScale * (fine.diagonal_extra[f] + fine.diagonal_extra[f + 1] +
                                  fine.diagonal_extra[f + s] + fine.diagonal_extra[f + s + 1]);
      coarse.weight_x[c] = kCoarseOperatorScale * (fine.weight_x[f + 1] + fine.weight_x[f + s + 1]);
      coarse.weight_y[c] = kCoarseOperatorScale * (fine.weight_y[f + s] + fine.weight_y[f + s + 1]);
    }
  }
}

void ComputeDiagonal(Level& level) {
  const int s = level.stride;
  const double* wx = level.weight_x.data();
  const double* wy = level.weight_y.data();
  for (int j = level.First(); j < level.End(); ++j) {
    const double d = level.diagonal_extra[j] + wx[j] + wx[j - 1] + wy[j] + wy[j - s];
    level.diagonal[j] = d;
    level.inverse_diagonal[j] = d > 0.0 ? 1.0 / d : 0.0;
    level.weight_x_v[j] = static_cast<Real>(wx[j]);
    level.weight_y_v[j] = static_cast<Real>(wy[j]);
    level.diagonal_extra_v[j] = static_cast<Real>(level.diagonal_extra[j]);
    level.inverse_diagonal_v[j] = static_cast<Real>(level.inverse_diagonal[j]);
  }
}

long ActiveCount(const Level& level) {
  return std::count(level.active.begin(), level.active.end(), std::uint8_t{1});
}

// out = A·u over the real cells (halo columns between rows come out zero).
void ApplyLevel(const Level& level, const std::vector<double>& in, std::vector<double>& out) {
  const int s = level.stride;
  const double* __restrict wx = level.weight_x.data();
  const double* __restrict wy = level.weight_y.data();
  const double* __restrict d = level.diagonal.data();
  const double* __restrict u = in.data();
  double* __restrict o = out.data();
  for (int j = level.First(); j < level.End(); ++j) {
    o[j] = d[j] * u[j] -
           (wx[j] * u[j + 1] + wx[j - 1] * u[j - 1] + wy[j] * u[j + s] + wy[j - s] * u[j - s]);
  }
}

// The row-wise steps of a V-cycle on one level (f the right-hand side, u the iterate).
enum class RowStep {
  kRedFromZero,  // Gauss-Seidel on the red cells ((x + y) even) of a zero iterate: u = f / diag
  kRed,          // Gauss-Seidel on the red cells
  kBlack,        // Gauss-Seidel on the black cells
  kResidual,     // r = f − A u
  kProlong,      // u += the coarse correction of the cell's aggregate
};

struct CycleRows {
  const Level& level;
  const Real* __restrict f;
  Real* __restrict u;
  Real* __restrict r;
  const Level* coarse;  // for kProlong
  const Real* __restrict coarse_x;

  void Run(RowStep step, int yy) const {
    const int s = level.stride;
    const Real* __restrict wx = level.weight_x_v.data();
    const Real* __restrict wy = level.weight_y_v.data();
    const Real* __restrict inv = level.inverse_diagonal_v.data();
    const int row = level.Index(0, yy), end = row + level.width;
    switch (step) {
      case RowStep::kRedFromZero:
        for (int j = row + (yy & 1); j < end; j += 2) u[j] = f[j] * inv[j];
        return;
      case RowStep::kRed:
      case RowStep::kBlack:
        for (int j = row + ((yy + (step == RowStep::kBlack)) & 1); j < end; j += 2) {
          u[j] = (f[j] + wx[j] * u[j + 1] + wx[j - 1] * u[j - 1] + wy[j] * u[j + s] +
                  wy[j - s] * u[j - s]) *
                 inv[j];
        }
        return;
      case RowStep::kResidual: {
        // In face differences, not d·u − Σ w·u_n: for the smooth components, which the coarse
        // levels must see, those two nearly cancel and single precision would lose them.
        const Real* __restrict e = level.diagonal_extra_v.data();
        for (int j = row; j < end; ++j) {
          const Real uj = u[j];
          r[j] = f[j] - e[j] * uj -
                 (wx[j] * (uj - u[j + 1]) + wx[j - 1] * (uj - u[j - 1]) + wy[j] * (uj - u[j + s]) +
                  wy[j - s] * (uj - u[j - s]));
        }
        return;
      }
      case RowStep::kProlong: {
        const Real* __restrict c = coarse_x + coarse->Index(0, yy / 2);
        for (int xx = 0; xx < level.width; ++xx) u[row + xx] += c[xx / 2];
        return;
      }
    }
  }
};

// Runs `steps` in order over the whole level as one wavefront: step k works on row y − k while
// step k − 1 works on row y. Each step reads only rows y − 1 … y + 1 of its predecessor's
// output, which are complete by then, and its successor has not touched them yet, so the result
// equals running the steps one after the other over the whole grid, in a single pass through
// memory.
void RunWavefront(const CycleRows& rows, const std::vector<RowStep>& steps) {
  const int m = static_cast<int>(steps.size()), h = rows.level.height;
  for (int y = 0; y < h + m - 1; ++y) {
    for (int k = 0; k < m; ++k) {
      const int row = y - k;
      if (row >= 0 && row < h) rows.Run(steps[static_cast<size_t>(k)], row);
    }
  }
}

}  // namespace

GridLaplacian::GridLaplacian(int width_cells, int height_cells) {
  Reset(width_cells, height_cells);
}

void GridLaplacian::Reset(int width_cells, int height_cells) {
  width = width_cells;
  height = height_cells;
  const size_t n = static_cast<size_t>(width_cells) * static_cast<size_t>(height_cells);
  active.assign(n, 0);
  weight_x.assign(n, 0.0);
  weight_y.assign(n, 0.0);
  diagonal_extra.assign(n, 0.0);
}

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

struct GridLaplacianSolver::Workspace {
  std::vector<Level> levels;  // levels[0] the caller's grid; only the first `depth` are in use
  size_t depth = 0;
  std::vector<double> u, r, z, z_previous, p, q;  // CG vectors, in the finest level's halo layout
  std::vector<int> coarse_index;  // coarsest level: cell → dense row, −1 if inactive
  Eigen::MatrixXd coarse_matrix;
  Eigen::LDLT<Eigen::MatrixXd> coarse_solver;
  Eigen::VectorXd coarse_rhs;
  // Pre-smoothing (red, black)^sweeps from a zero iterate, then the residual; prolongation,
  // then post-smoothing (black, red)^sweeps: the adjoint order, so the cycle is symmetric.
  std::vector<RowStep> pre_steps, post_steps;

  void Build(const GridLaplacian& a, const GridSolverOptions& options) {
    if (levels.empty()) levels.emplace_back();
    LoadFinest(a, levels[0]);
    depth = 1;
    if (options.multigrid) {
      for (;;) {
        const Level& last = levels[depth - 1];
        if (ActiveCount(last) <= options.coarsest_cells || (last.width <= 2 && last.height <= 2)) {
          break;
        }
        if (levels.size() == depth) levels.emplace_back();
        Coarsen(levels[depth - 1], levels[depth]);
        ++depth;
      }
    }
    for (size_t l = 0; l < depth; ++l) ComputeDiagonal(levels[l]);
    if (options.multigrid) FactorCoarsest();
    pre_steps.assign({RowStep::kRedFromZero, RowStep::kBlack});
    post_steps.assign({RowStep::kProlong});
    for (int k = 0; k < options.smoothing_sweeps; ++k) {
      if (k > 0) pre_steps.insert(pre_steps.end(), {RowStep::kRed, RowStep::kBlack});
      post_steps.insert(post_steps.end(), {RowStep::kBlack, RowStep::kRed});
    }
    pre_steps.push_back(RowStep::kResidual);
    const size_t n = levels[0].active.size();
    for (std::vector<double>* v : {&u, &r, &z, &z_previous, &p, &q}) {
      if (v->size() != n) v->assign(n, 0.0);
    }
  }

  void FactorCoarsest() {
    const Level& level = levels[depth - 1];
    coarse_index.assign(level.active.size(), -1);
    int n = 0;
    for (int j = level.First(); j < level.End(); ++j) {
      if (level.active[j]) coarse_index[j] = n++;
    }
    coarse_matrix.setZero(n, n);
    const int s = level.stride;
    for (int j = level.First(); j < level.End(); ++j) {
      const int k = coarse_index[j];
      if (k < 0) continue;
      coarse_matrix(k, k) = level.diagonal[j];
      for (const auto& [neighbour, weight] :
           {std::pair{j + 1, level.weight_x[j]}, std::pair{j + s, level.weight_y[j]}}) {
        if (weight == 0.0) continue;
        const int l = coarse_index[neighbour];
        coarse_matrix(k, l) = coarse_matrix(l, k) = -weight;
      }
    }
    coarse_solver.compute(coarse_matrix);
    coarse_rhs.resize(n);
  }

  // x = M⁻¹ f on level l by one V-cycle (f and x in that level's layout).
  void Cycle(size_t l, const std::vector<Real>& f, std::vector<Real>& x) {
    Level& level = levels[l];
    if (l + 1 == depth) {
      for (size_t j = 0; j < f.size(); ++j) {
        if (coarse_index[j] >= 0) coarse_rhs[coarse_index[j]] = f[j];
      }
      const Eigen::VectorXd solution = coarse_solver.solve(coarse_rhs);
      std::fill(x.begin(), x.end(), Real{0});
      for (size_t j = 0; j < f.size(); ++j) {
        if (coarse_index[j] >= 0) x[j] = static_cast<Real>(solution[coarse_index[j]]);
      }
      return;
    }
    Level& coarse = levels[l + 1];
    const CycleRows rows{level, f.data(), x.data(), level.r.data(), &coarse, coarse.x.data()};
    RunWavefront(rows, pre_steps);
    const int s = level.stride;
    for (int yc = 0; yc < coarse.height; ++yc) {
      for (int xc = 0; xc < coarse.width; ++xc) {
        const int j = level.Index(2 * xc, 2 * yc);
        coarse.b[coarse.Index(xc, yc)] =
            level.r[j] + level.r[j + 1] + level.r[j + s] + level.r[j + s + 1];
      }
    }
    Cycle(l + 1, coarse.b, coarse.x);
    // Inactive cells pick up the aggregate's value in kProlong; the sweeps reset them to zero.
    RunWavefront(rows, post_steps);
  }

  void Precondition(const GridSolverOptions& options) {
    if (options.multigrid) {
      Level& fine = levels[0];
      for (size_t j = 0; j < r.size(); ++j) fine.b[j] = static_cast<Real>(r[j]);
      Cycle(0, fine.b, fine.x);
      for (size_t j = 0; j < z.size(); ++j) z[j] = fine.x[j];
      return;
    }
    const std::vector<double>& inv = levels[0].inverse_diagonal;
    for (size_t j = 0; j < r.size(); ++j) z[j] = inv[j] * r[j];
  }
};

GridLaplacianSolver::GridLaplacianSolver() : workspace_(std::make_unique<Workspace>()) {}
GridLaplacianSolver::~GridLaplacianSolver() = default;
GridLaplacianSolver::GridLaplacianSolver(const GridLaplacianSolver& other)
    : workspace_(std::make_unique<Workspace>(*other.workspace_)) {}
GridLaplacianSolver& GridLaplacianSolver::operator=(const GridLaplacianSolver& other) {
  if (this != &other) workspace_ = std::make_unique<Workspace>(*other.workspace_);
  return *this;
}
GridLaplacianSolver::GridLaplacianSolver(GridLaplacianSolver&&) noexcept = default;
GridLaplacianSolver& GridLaplacianSolver::operator=(GridLaplacianSolver&&) noexcept = default;

GridSolveResult GridLaplacianSolver::Solve(const GridLaplacian& a, const std::vector<double>& b,
                                           std::vector<double>& u,
                                           const GridSolverOptions& options) {
  const size_t n = a.active.size();
  if (options.smoothing_sweeps < 1) {
    throw std::invalid_argument("GridLaplacianSolver: smoothing_sweeps must be at least 1");
  }
  if (b.size() != n || (!u.empty() && u.size() != n) || a.weight_x.size() != n ||
      a.weight_y.size() != n || a.diagonal_extra.size() != n ||
      n != static_cast<size_t>(a.width) * static_cast<size_t>(a.height)) {
    throw std::invalid_argument("GridLaplacianSolver: operator, b and u sizes differ");
  }
  double b_norm2 = 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (a.active[i]) b_norm2 += b[i] * b[i];
  }
  const double b_norm = std::sqrt(b_norm2);
  GridSolveResult result;
  if (b_norm == 0.0) {
    u.assign(n, 0.0);
    result.converged = true;
    return result;
  }
  if (!workspace_) workspace_ = std::make_unique<Workspace>();
  Workspace& ws = *workspace_;
  ws.Build(a, options);
  const Level& fine = ws.levels[0];
  const int w = a.width;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x, j = fine.Index(x, y);
      const bool on = a.active[i] != 0;
      ws.r[j] = on ? b[i] : 0.0;
      ws.u[j] = on && !u.empty() ? u[i] : 0.0;
    }
  }
  u.assign(n, 0.0);
  ApplyLevel(fine, ws.u, ws.q);
  for (int j = fine.First(); j < fine.End(); ++j) ws.r[j] -= ws.q[j];
  result.relative_residual = std::sqrt(Dot(ws.r, ws.r)) / b_norm;
  if (result.relative_residual > options.relative_tolerance && options.max_iterations > 0) {
    ws.Precondition(options);
    ws.p = ws.z;
    double rz = Dot(ws.r, ws.z);
    for (;;) {
      ApplyLevel(fine, ws.p, ws.q);
      const double alpha = rz / Dot(ws.p, ws.q);
      for (size_t j = 0; j < ws.u.size(); ++j) {
        ws.u[j] += alpha * ws.p[j];
        ws.r[j] -= alpha * ws.q[j];
      }
      ++result.iterations;
      result.relative_residual = std::sqrt(Dot(ws.r, ws.r)) / b_norm;
      if (result.relative_residual <= options.relative_tolerance ||
          result.iterations >= options.max_iterations) {
        break;
      }
      std::swap(ws.z, ws.z_previous);
      ws.Precondition(options);
      const double rz_next = Dot(ws.r, ws.z);
      const double beta = (rz_next - Dot(ws.r, ws.z_previous)) / rz;
      rz = rz_next;
      for (size_t j = 0; j < ws.p.size(); ++j) ws.p[j] = ws.z[j] + beta * ws.p[j];
    }
  }
  result.converged = result.relative_residual <= options.relative_tolerance;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (a.active[i]) u[i] = ws.u[fine.Index(x, y)];
    }
  }
  return result;
}

GridSolveResult SolveGridLaplacian(const GridLaplacian& a, const std::vector<double>& b,
                                   std::vector<double>& u, const GridSolverOptions& options) {
  GridLaplacianSolver solver;
  return solver.Solve(a, b, u, options);
}

}  // namespace fbn::nav
