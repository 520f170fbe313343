#include "nav/grid_laplacian_solver.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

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

// One level of the hierarchy. The operator (double, for CG, coarsening and the coarsest solve)
// is stored with a one-cell halo: cell (x, y) at (y + 1)·stride + x + 1, stride = width + 2.
// Every halo entry is zero and stays zero (only real cells are written), and faces towards
// inactive cells and across the border have zero weight, so stencils need no tests.
//
// The V-cycle's copy (Real) is split by colour, red (x + y even) and black, so that a
// Gauss-Seidel sweep over one colour reads and writes contiguous memory: cell (x, y) of colour
// (x + y) & 1 sits at (y + 1)·half_stride + x / 2 + 1 of that colour's arrays, half_stride =
// (width + 1) / 2 + 2, again with a zero halo (and zero unused slots at odd row ends). In row y
// (parity p = y & 1) red cell k has its black neighbours west at k + p − 1, east at k + p and
// north and south at k; black cell k has its red neighbours west at k − p, east at k + 1 − p,
// north and south at k. Each cell owns its east and south face.
struct Level {
  int width = 0;
  int height = 0;
  int stride = 0;
  int half_stride = 0;
  std::vector<std::uint8_t> active;
  std::vector<double> weight_x, weight_y, diagonal_extra;
  std::vector<double> diagonal;  // zero on inactive cells
  // Per colour: east and south face weights, Dirichlet coupling, inverse diagonal, and the
  // iterate, right-hand side and residual.
  std::array<std::vector<Real>, 2> east, south, extra, inverse, x, b, r;
  // The same split in double for CG, both colours in one vector: red, then black at `half`.
  size_t half = 0;
  std::vector<double> cg_east, cg_south, cg_diagonal;

  int Index(int xx, int yy) const { return (yy + 1) * stride + xx + 1; }
  int First() const { return Index(0, 0); }
  int End() const { return Index(width - 1, height - 1) + 1; }
  int HalfIndex(int xx, int yy) const { return (yy + 1) * half_stride + xx / 2 + 1; }
  // Cells of `colour` in row yy.
  int HalfCount(int yy, int colour) const { return (width - ((yy + colour) & 1) + 1) / 2; }

  // Reallocates (zeroed) only when the size changes.
  void Resize(int w, int h) {
    if (w == width && h == height) return;
    width = w;
    height = h;
    stride = w + 2;
    half_stride = (w + 1) / 2 + 2;
    const size_t n = static_cast<size_t>(w + 2) * static_cast<size_t>(h + 2);
    active.assign(n, 0);
    for (std::vector<double>* v : {&weight_x, &weight_y, &diagonal_extra, &diagonal}) {
      v->assign(n, 0.0);
    }
    half = static_cast<size_t>(half_stride) * static_cast<size_t>(h + 2);
    for (auto* v : {&east, &south, &extra, &inverse, &x, &b, &r}) {
      for (std::vector<Real>& c : *v) c.assign(half, Real{0});
    }
    for (std::vector<double>* v : {&cg_east, &cg_south, &cg_diagonal}) {
      v->assign(2 * half, 0.0);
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

// One colour of one row: from the halo-layout operator at every other cell (wx, wy, e at cell
// j = 2k, their predecessors at j − 1 and j − s) to the diagonal d and the colour-split
// copies. Restrict-qualified so that it vectorises.
void SplitRow(int n, int s, const double* __restrict wx, const double* __restrict wy,
              const double* __restrict e, double* __restrict d, Real* __restrict east,
              Real* __restrict south, Real* __restrict extra, Real* __restrict inverse) {
  for (int k = 0; k < n; ++k) {
    const int j = 2 * k;
    const double dj = e[j] + wx[j] + wx[j - 1] + wy[j] + wy[j - s];
    d[j] = dj;
    east[k] = static_cast<Real>(wx[j]);
    south[k] = static_cast<Real>(wy[j]);
    extra[k] = static_cast<Real>(e[j]);
    const Real dr = static_cast<Real>(dj);
    inverse[k] = dr > Real{0} ? Real{1} / dr : Real{0};
  }
}

// The diagonal, and the colour-split copies of the operator: Real for the V-cycle and, with
// `for_cg` (the finest level), double for CG. Walks each row colour by colour, in split order.
void ComputeDiagonal(Level& level, bool for_cg) {
  const int s = level.stride, hs = level.half_stride;
  for (int yy = 0; yy < level.height; ++yy) {
    for (int c = 0; c < 2; ++c) {
      const int o = (yy + 1) * hs + 1, n = level.HalfCount(yy, c);
      const int first = level.Index((yy + c) & 1, yy);
      SplitRow(n, s, level.weight_x.data() + first, level.weight_y.data() + first,
               level.diagonal_extra.data() + first, level.diagonal.data() + first,
               level.east[c].data() + o, level.south[c].data() + o, level.extra[c].data() + o,
               level.inverse[c].data() + o);
      if (!for_cg) continue;
      const size_t cg = c * level.half + static_cast<size_t>(o);
      for (int k = 0; k < n; ++k) {
        const int j = first + 2 * k;
        level.cg_east[cg + k] = level.weight_x[j];
        level.cg_south[cg + k] = level.weight_y[j];
        level.cg_diagonal[cg + k] = level.diagonal[j];
      }
    }
  }
}

long ActiveCount(const Level& level) {
  return std::count(level.active.begin(), level.active.end(), std::uint8_t{1});
}

// Calls visit(i, j) for every cell of the level, colour by colour along each row: i = y·width + x
// (the caller's layout), j the cell's index in the CG layout.
template <typename Visit>
void ForEachCell(const Level& level, Visit visit) {
  for (int yy = 0; yy < level.height; ++yy) {
    for (int c = 0; c < 2; ++c) {
      const size_t j = c * level.half + static_cast<size_t>((yy + 1) * level.half_stride + 1);
      const size_t i = static_cast<size_t>(yy) * static_cast<size_t>(level.width) +
                       static_cast<size_t>((yy + c) & 1);
      const int n = level.HalfCount(yy, c);
      for (int k = 0; k < n; ++k) visit(i + 2 * static_cast<size_t>(k), j + static_cast<size_t>(k));
    }
  }
}

// Offsets, within a row of the colour-split storage, of the west and east neighbours of a cell
// of colour c in a row of parity p (see Level).
int WestOffset(int c, int p) { return c == 0 ? p - 1 : -p; }
int EastOffset(int c, int p) { return c == 0 ? p : 1 - p; }

// q = A·u on the cells of one colour in one row of the CG layout (d the diagonal; the other
// arguments as for SweepRow below).
void ApplyRow(int n, int west, int east, int hs, const double* __restrict d,
              const double* __restrict we, const double* __restrict ww, const double* __restrict ws,
              const double* __restrict wn, const double* __restrict u, const double* __restrict v,
              double* __restrict q) {
  for (int k = 0; k < n; ++k) {
    q[k] = d[k] * u[k] - (we[k] * v[k + east] + ww[k + west] * v[k + west] + ws[k] * v[k + hs] +
                          wn[k] * v[k - hs]);
  }
}

// out = A·u in the CG (double, colour-split) layout; unused slots stay zero. Returns u·out.
double ApplyLevel(const Level& level, const std::vector<double>& in, std::vector<double>& out) {
  const int hs = level.half_stride;
  double dot0 = 0.0, dot1 = 0.0;
  for (int yy = 0; yy < level.height; ++yy) {
    for (int c = 0; c < 2; ++c) {
      const size_t o = c * level.half + static_cast<size_t>((yy + 1) * hs + 1);
      const size_t other = (1 - c) * level.half + static_cast<size_t>((yy + 1) * hs + 1);
      const int n = level.HalfCount(yy, c), west = WestOffset(c, yy & 1),
                east = EastOffset(c, yy & 1);
      const double* u = in.data() + o;
      double* q = out.data() + o;
      ApplyRow(n, west, east, hs, level.cg_diagonal.data() + o, level.cg_east.data() + o,
               level.cg_east.data() + other, level.cg_south.data() + o,
               level.cg_south.data() + other - hs, u, in.data() + other, q);
      // The row is in cache: the dot product in a second, separate pass over it.
      for (int k = 0; k + 1 < n; k += 2) {
        dot0 += u[k] * q[k];
        dot1 += u[k + 1] * q[k + 1];
      }
      if (n % 2) dot0 += u[n - 1] * q[n - 1];
    }
  }
  return dot0 + dot1;
}

// The row-wise steps of a V-cycle on one level (f the right-hand side, u the iterate).
enum class RowStep {
  kRedFromZero,  // Gauss-Seidel on the red cells ((x + y) even) of a zero iterate: u = f / diag
  kRed,          // Gauss-Seidel on the red cells
  kBlack,        // Gauss-Seidel on the black cells
  kResidual,     // r = f − A u
  kProlong,      // u += the coarse correction of the cell's aggregate
};

// Row kernels on the colour-split storage: the cells of one colour in one row, n of them, with
// own east and south faces we, ws, the west neighbour's east face ww, the north neighbour's
// south face wn and the other colour's iterate v (see Level for the offsets). Restrict-qualified
// parameters: the compiler vectorises without run-time alias checks.
void SweepRow(int n, int west, int east, int hs, const Real* __restrict f,
              const Real* __restrict inv, const Real* __restrict we, const Real* __restrict ww,
              const Real* __restrict ws, const Real* __restrict wn, const Real* __restrict v,
              Real* __restrict u) {
  for (int k = 0; k < n; ++k) {
    u[k] = (f[k] + we[k] * v[k + east] + ww[k + west] * v[k + west] + ws[k] * v[k + hs] +
            wn[k] * v[k - hs]) *
           inv[k];
  }
}

// r = f − A u in face differences, not d·u − Σ w·u_n: for the smooth components, which the
// coarse levels must see, those two nearly cancel and single precision would lose them.
void ResidualRow(int n, int west, int east, int hs, const Real* __restrict f,
                 const Real* __restrict e, const Real* __restrict we, const Real* __restrict ww,
                 const Real* __restrict ws, const Real* __restrict wn, const Real* __restrict v,
                 const Real* __restrict u, Real* __restrict r) {
  for (int k = 0; k < n; ++k) {
    const Real uk = u[k];
    r[k] = f[k] - e[k] * uk -
           (we[k] * (uk - v[k + east]) + ww[k + west] * (uk - v[k + west]) +
            ws[k] * (uk - v[k + hs]) + wn[k] * (uk - v[k - hs]));
  }
}

void ScaleRow(int n, const Real* __restrict f, const Real* __restrict inv, Real* __restrict u) {
  for (int k = 0; k < n; ++k) u[k] = f[k] * inv[k];
}

void AddRow(int n, const Real* __restrict add, Real* __restrict u) {
  for (int k = 0; k < n; ++k) u[k] += add[k];
}

struct CycleRows {
  Level& level;
  const Level* coarse;      // for kProlong
  std::vector<Real>& line;  // scratch: one coarse row in natural order

  // Gauss-Seidel on the cells of colour c in row yy; r = f − A u there for `residual`.
  void Stencil(int c, int yy, bool residual) const {
    const int hs = level.half_stride, o = (yy + 1) * hs + 1, n = level.HalfCount(yy, c);
    const int west = WestOffset(c, yy & 1), east = EastOffset(c, yy & 1);
    const Real* we = level.east[c].data() + o;
    const Real* ww = level.east[1 - c].data() + o;
    const Real* ws = level.south[c].data() + o;
    const Real* wn = level.south[1 - c].data() + o - hs;
    const Real* v = level.x[1 - c].data() + o;
    if (residual) {
      ResidualRow(n, west, east, hs, level.b[c].data() + o, level.extra[c].data() + o, we, ww, ws,
                  wn, v, level.x[c].data() + o, level.r[c].data() + o);
    } else {
      SweepRow(n, west, east, hs, level.b[c].data() + o, level.inverse[c].data() + o, we, ww, ws,
               wn, v, level.x[c].data() + o);
    }
  }

  // Fine cell k of either colour in row yy lies in aggregate column k (x / 2 = k for both).
  void Prolong(int yy) const {
    const int yc = yy / 2, pc = yc & 1, oc = (yc + 1) * coarse->half_stride + 1;
    for (int c = 0; c < 2; ++c) {
      const Real* cx = coarse->x[c].data() + oc;
      // Coarse cell kc of colour c sits at column 2·kc + (c + pc) % 2.
      const int first = (c + pc) & 1;
      for (int kc = 0; kc < coarse->HalfCount(yc, c); ++kc) {
        line[static_cast<size_t>(2 * kc + first)] = cx[kc];
      }
    }
    const int o = (yy + 1) * level.half_stride + 1;
    for (int c = 0; c < 2; ++c) AddRow(level.HalfCount(yy, c), line.data(), level.x[c].data() + o);
  }

  void Run(RowStep step, int yy) const {
    const int o = (yy + 1) * level.half_stride + 1;
    switch (step) {
      case RowStep::kRedFromZero:
        return ScaleRow(level.HalfCount(yy, 0), level.b[0].data() + o, level.inverse[0].data() + o,
                        level.x[0].data() + o);
      case RowStep::kRed:
        return Stencil(0, yy, false);
      case RowStep::kBlack:
        return Stencil(1, yy, false);
      case RowStep::kResidual:
        Stencil(0, yy, true);
        return Stencil(1, yy, true);
      case RowStep::kProlong:
        return Prolong(yy);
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
  // CG vectors in the finest level's colour-split layout, for a grid of cg_width × cg_height:
  // their unused slots must be zero, so they are reset whenever the grid's shape changes (two
  // shapes can have storage of one size).
  std::vector<double> u, r, z, p, q;
  int cg_width = -1, cg_height = -1;
  std::vector<int> coarse_index;  // coarsest level: cell → matrix row, −1 if inactive
  std::vector<Eigen::Triplet<double>> coarse_entries;
  Eigen::SparseMatrix<double> coarse_matrix;
  // The coarsest level's sparse LDLᵀ, made again by every Build: a copy starts without one.
  struct CoarseFactor {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
    CoarseFactor() = default;
    CoarseFactor(const CoarseFactor&) {}
    CoarseFactor& operator=(const CoarseFactor&) { return *this; }
  } coarse_solver;
  Eigen::VectorXd coarse_rhs, coarse_solution;
  // Pre-smoothing (red, black)^sweeps from a zero iterate, then the residual; prolongation,
  // then post-smoothing (black, red)^sweeps: the adjoint order, so the cycle is symmetric.
  std::vector<RowStep> pre_steps, post_steps;
  std::vector<Real> line;  // CycleRows' scratch row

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
    for (size_t l = 0; l < depth; ++l) ComputeDiagonal(levels[l], l == 0);
    if (options.multigrid) FactorCoarsest();
    line.resize(static_cast<size_t>(levels[0].width));
    pre_steps.assign({RowStep::kRedFromZero, RowStep::kBlack});
    post_steps.assign({RowStep::kProlong});
    for (int k = 0; k < options.smoothing_sweeps; ++k) {
      if (k > 0) pre_steps.insert(pre_steps.end(), {RowStep::kRed, RowStep::kBlack});
      post_steps.insert(post_steps.end(), {RowStep::kBlack, RowStep::kRed});
    }
    pre_steps.push_back(RowStep::kResidual);
    if (cg_width != a.width || cg_height != a.height) {
      cg_width = a.width;
      cg_height = a.height;
      for (std::vector<double>* v : {&u, &r, &z, &p, &q})
        v->assign(levels[0].cg_diagonal.size(), 0.0);
    }
  }

  void FactorCoarsest() {
    const Level& level = levels[depth - 1];
    coarse_index.assign(level.active.size(), -1);
    int n = 0;
    for (int j = level.First(); j < level.End(); ++j) {
      if (level.active[j]) coarse_index[j] = n++;
    }
    coarse_entries.clear();
    const int s = level.stride;
    for (int j = level.First(); j < level.End(); ++j) {
      const int k = coarse_index[j];
      if (k < 0) continue;
      coarse_entries.emplace_back(k, k, level.diagonal[j]);
      for (const auto& [neighbour, weight] :
           {std::pair{j + 1, level.weight_x[j]}, std::pair{j + s, level.weight_y[j]}}) {
        if (weight == 0.0) continue;
        const int l = coarse_index[neighbour];
        coarse_entries.emplace_back(k, l, -weight);
        coarse_entries.emplace_back(l, k, -weight);
      }
    }
    coarse_matrix.resize(n, n);
    coarse_matrix.setFromTriplets(coarse_entries.begin(), coarse_entries.end());
    coarse_solver.ldlt.compute(coarse_matrix);
    // With A positive definite (Solve's contract) the Galerkin operator is on every level, so
    // LDLᵀ without pivoting holds.
    if (coarse_solver.ldlt.info() != Eigen::Success) {
      throw std::logic_error("GridLaplacianSolver: the coarsest level is not positive definite");
    }
    coarse_rhs.resize(n);
  }

  // level.x = M⁻¹ level.b on level l by one V-cycle.
  void Cycle(size_t l) {
    Level& level = levels[l];
    if (l + 1 == depth) {
      for (int yy = 0; yy < level.height; ++yy) {
        for (int xx = 0; xx < level.width; ++xx) {
          const int k = coarse_index[level.Index(xx, yy)];
          if (k >= 0) coarse_rhs[k] = level.b[(xx + yy) & 1][level.HalfIndex(xx, yy)];
        }
      }
      coarse_solution = coarse_solver.ldlt.solve(coarse_rhs);
      for (int yy = 0; yy < level.height; ++yy) {
        for (int xx = 0; xx < level.width; ++xx) {
          const int k = coarse_index[level.Index(xx, yy)];
          level.x[(xx + yy) & 1][level.HalfIndex(xx, yy)] =
              k >= 0 ? static_cast<Real>(coarse_solution[k]) : Real{0};
        }
      }
      return;
    }
    Level& coarse = levels[l + 1];
    const CycleRows rows{level, &coarse, line};
    RunWavefront(rows, pre_steps);
    // Aggregate (xc, yc): red and black cell xc of fine rows 2yc and 2yc + 1.
    const int hs = level.half_stride;
    for (int yc = 0; yc < coarse.height; ++yc) {
      const int o = (2 * yc + 1) * hs + 1;
      const Real* r0 = level.r[0].data() + o;
      const Real* r1 = level.r[1].data() + o;
      for (int xc = 0; xc < coarse.width; ++xc) {
        coarse.b[(xc + yc) & 1][coarse.HalfIndex(xc, yc)] =
            r0[xc] + r1[xc] + r0[xc + hs] + r1[xc + hs];
      }
    }
    Cycle(l + 1);
    // Inactive cells pick up the aggregate's value in kProlong; the sweeps reset them to zero.
    RunWavefront(rows, post_steps);
  }

  // The preconditioned residual z = M⁻¹ r is left where it is made (multigrid: the finest
  // level's iterate, in Real; Jacobi: z) and used through these two, so it is never copied.
  // Returns r·z.
  double Precondition(const GridSolverOptions& options) {
    if (!options.multigrid) {
      const std::vector<double>& d = levels[0].cg_diagonal;
      for (size_t j = 0; j < r.size(); ++j) z[j] = d[j] > 0.0 ? r[j] / d[j] : 0.0;
      return Dot(r, z);
    }
    Level& fine = levels[0];
    Cycle(0);
    double s0 = 0.0, s1 = 0.0;
    for (int c = 0; c < 2; ++c) {
      const double* rc = r.data() + c * fine.half;
      const Real* xc = fine.x[c].data();
      for (size_t j = 0; j + 1 < fine.half; j += 2) {
        s0 += rc[j] * xc[j];
        s1 += rc[j + 1] * xc[j + 1];
      }
      if (fine.half % 2) s0 += rc[fine.half - 1] * xc[fine.half - 1];
    }
    return s0 + s1;
  }

  // p = z + β·p.
  void UpdateDirection(const GridSolverOptions& options, double beta) {
    if (!options.multigrid) {
      for (size_t j = 0; j < p.size(); ++j) p[j] = z[j] + beta * p[j];
      return;
    }
    const Level& fine = levels[0];
    for (int c = 0; c < 2; ++c) {
      double* pc = p.data() + c * fine.half;
      const Real* xc = fine.x[c].data();
      for (size_t j = 0; j < fine.half; ++j) pc[j] = xc[j] + beta * pc[j];
    }
  }

  // u += α·p, r −= α·q, the finest level's right-hand side = r; returns r·r.
  double UpdateIterate(double alpha) {
    Level& fine = levels[0];
    double s0 = 0.0, s1 = 0.0;
    for (int c = 0; c < 2; ++c) {
      const size_t o = c * fine.half;
      double* __restrict uc = u.data() + o;
      double* __restrict rc = r.data() + o;
      const double* __restrict pc = p.data() + o;
      const double* __restrict qc = q.data() + o;
      Real* __restrict bc = fine.b[c].data();
      for (size_t j = 0; j < fine.half; ++j) {
        uc[j] += alpha * pc[j];
        const double rj = rc[j] - alpha * qc[j];
        rc[j] = rj;
        bc[j] = static_cast<Real>(rj);
      }
      for (size_t j = 0; j + 1 < fine.half; j += 2) {
        s0 += rc[j] * rc[j];
        s1 += rc[j + 1] * rc[j + 1];
      }
      if (fine.half % 2) s0 += rc[fine.half - 1] * rc[fine.half - 1];
    }
    return s0 + s1;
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
  const bool guess = !u.empty();
  ForEachCell(fine, [&](size_t i, size_t j) {
    const bool on = a.active[i] != 0;
    ws.r[j] = on ? b[i] : 0.0;
    ws.u[j] = on && guess ? u[i] : 0.0;
  });
  u.assign(n, 0.0);
  // r = b − A u (u the initial guess), through the update with α = 0 after q = A u, p = u.
  ws.p = ws.u;
  ApplyLevel(fine, ws.p, ws.q);
  ws.p.assign(ws.p.size(), 0.0);
  for (size_t j = 0; j < ws.r.size(); ++j) ws.r[j] -= ws.q[j];
  result.relative_residual = std::sqrt(ws.UpdateIterate(0.0)) / b_norm;
  if (result.relative_residual > options.relative_tolerance && options.max_iterations > 0) {
    double rz = ws.Precondition(options);
    ws.UpdateDirection(options, 0.0);
    for (;;) {
      const double alpha = rz / ApplyLevel(fine, ws.p, ws.q);
      result.relative_residual = std::sqrt(ws.UpdateIterate(alpha)) / b_norm;
      ++result.iterations;
      if (result.relative_residual <= options.relative_tolerance ||
          result.iterations >= options.max_iterations) {
        break;
      }
      const double rz_next = ws.Precondition(options);
      ws.UpdateDirection(options, rz_next / rz);
      rz = rz_next;
    }
  }
  result.converged = result.relative_residual <= options.relative_tolerance;
  ForEachCell(fine, [&](size_t i, size_t j) { u[i] = a.active[i] ? ws.u[j] : 0.0; });
  return result;
}

GridSolveResult SolveGridLaplacian(const GridLaplacian& a, const std::vector<double>& b,
                                   std::vector<double>& u, const GridSolverOptions& options) {
  GridLaplacianSolver solver;
  return solver.Solve(a, b, u, options);
}

}  // namespace fbn::nav
