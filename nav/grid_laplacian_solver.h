#pragma once
/// @file
/// Weighted grid Laplacians and their solver: conjugate gradients preconditioned by one
/// geometric-aggregation multigrid V-cycle.
///
/// Layout: cell (x, y) has index y·width + x. The operator acts on the active cells only:
///
///     (A u)_i = (Σ_n w_in + d_i) u_i − Σ_n w_in u_n
///
/// with w_in ≥ 0 the face weight between 4-neighbours i and n (weight_x[i] couples (x, y) with
/// (x + 1, y), weight_y[i] couples (x, y) with (x, y + 1); a zero weight is an insulating face)
/// and d_i ≥ 0 the coupling to Dirichlet values outside the system (folded into the right-hand
/// side by the caller). A is symmetric; it is positive definite when every connected group of
/// active cells has some d_i > 0.
///
/// Preconditioner: cells are aggregated 2×2 per level, the coarse operator is ½·PᵀAP with P the
/// piecewise-constant prolongation (the ½ makes the Galerkin operator of aggregation match the
/// rediscretised coarse Laplacian; Braess 1995), smoothing is red-black Gauss-Seidel (red then
/// black before the coarse correction, black then red after it, so the cycle is symmetric) and
/// the coarsest level is solved exactly by a sparse Cholesky (LDLᵀ) factorisation. The V-cycle runs
/// in single precision (it only preconditions; rounding costs one or two CG iterations); CG, its
/// residual and the stopping test are double.
///
/// Workspace: GridLaplacianSolver keeps the hierarchy's buffers between solves; a solve on a
/// grid of the size of the previous one allocates nothing (the planner solves once per frame on
/// the image grid). Internally every level is stored split by colour (red cells, black cells),
/// each row with a one-cell halo of zero weight, so a red-black sweep and the operator run over
/// contiguous memory with no border tests; CG works in the same layout, and each smoothing phase
/// of a V-cycle is one pass through memory (a wavefront over the rows).

#include <cstdint>
#include <memory>
#include <vector>

namespace fbn::nav {

struct GridLaplacian {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> active;    ///< 1 for a cell in the system
  std::vector<double> weight_x;        ///< face (x, y)–(x + 1, y)
  std::vector<double> weight_y;        ///< face (x, y)–(x, y + 1)
  std::vector<double> diagonal_extra;  ///< Dirichlet couplings d_i

  /// An all-inactive operator of the given size.
  GridLaplacian(int width_cells, int height_cells);
  GridLaplacian() = default;

  /// Makes this the all-inactive operator of the given size, reusing the buffers' storage.
  void Reset(int width_cells, int height_cells);

  /// out = A·u (out is zero on inactive cells).
  void Apply(const std::vector<double>& u, std::vector<double>& out) const;
};

struct GridSolverOptions {
  double relative_tolerance = 1e-10;  ///< stop when ‖b − A u‖₂ ≤ tolerance · ‖b‖₂
  int max_iterations = 200;
  int smoothing_sweeps = 2;  ///< red-black sweeps before and after each coarse correction, ≥ 1
  int coarsest_cells = 256;  ///< coarsen until at most this many active cells remain
  bool multigrid = true;     ///< false: Jacobi (diagonal) preconditioning, for comparison
};

struct GridSolveResult {
  bool converged = false;
  int iterations = 0;
  double relative_residual = 0.0;
};

/// The solver with its reusable workspace (the multigrid hierarchy and the CG vectors). Not
/// thread-safe: one object per thread. Copies carry the workspace along; it holds no results.
class GridLaplacianSolver {
 public:
  GridLaplacianSolver();
  ~GridLaplacianSolver();
  GridLaplacianSolver(const GridLaplacianSolver& other);
  GridLaplacianSolver& operator=(const GridLaplacianSolver& other);
  GridLaplacianSolver(GridLaplacianSolver&&) noexcept;
  GridLaplacianSolver& operator=(GridLaplacianSolver&&) noexcept;

  /// Solves A u = b by preconditioned CG; u holds the initial guess on entry (empty or zero is
  /// fine) and the solution on exit. b is sized width·height; inactive entries are ignored and
  /// zeroed in u. Throws std::invalid_argument for smoothing_sweeps < 1 or mismatched sizes.
  /// A must be positive definite (every connected group of active cells holds some d_i > 0;
  /// the planners pin a cell or hold Dirichlet cells): on a singular A the solve does not
  /// converge. The coarsest level is factorised without pivoting; a zero pivot there throws
  /// std::logic_error.
  GridSolveResult Solve(const GridLaplacian& a, const std::vector<double>& b,
                        std::vector<double>& u, const GridSolverOptions& options = {});

 private:
  struct Workspace;
  std::unique_ptr<Workspace> workspace_;
};

/// One solve with a fresh workspace (GridLaplacianSolver::Solve).
GridSolveResult SolveGridLaplacian(const GridLaplacian& a, const std::vector<double>& b,
                                   std::vector<double>& u, const GridSolverOptions& options = {});

}  // namespace fbn::nav
