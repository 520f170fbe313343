#pragma once
/// @file
/// A multigrid preconditioner for the CG of the CLG system (paper section 2.2; docs/flow.md,
/// "Solver"). The system of one warp is A = D − G on the pixel grid: per pixel a symmetric 2×2
/// block D (the structure tensor J_ρ plus α times the pixel's weighted degree) and, between
/// 4-neighbours, α times the edge weight g_ij on each flow component:
///
///     (A x)_i = D_i x_i − Σ_{j∈N(i)} α g_ij x_j.
///
/// Coarser grids aggregate 2×2 pixels and carry the Galerkin operator Pᵀ A P of piecewise-
/// constant prolongation P (Σ of the blocks, minus the aggregate's inner edges; coarse edge
/// weights the sums of the fine edges between two aggregates), so each is of the same form and
/// SPD. One application is a V-cycle: damped block-Jacobi pre-smoothing, the coarse correction,
/// the same smoothing after; the coarsest grid gets a few damped block-Jacobi sweeps. The cycle
/// is symmetric, and positive definite for the damping used (ω < 1), as CG requires.
/// Vectors use the layout of SolveClgIncrement: a u plane then a v plane, each the grid padded
/// by one zero ghost pixel all round.
/// Each grid but the coarsest takes two passes over its rows, each row's values computed as by
/// separate passes: down, the pre-smoothing one row ahead of the residual and its restriction;
/// up, the prolongation one row ahead of the residual and the post-smoothing one row behind it.
/// The passes of large grids run on OpenCV's threads in ranges of rows (ForRanges), the rows
/// that end the ranges done before or after them, so the result does not depend on the thread
/// count.

#include <cstddef>
#include <vector>

#include "nav/row_ranges.h"

namespace fbn::nav {

class ClgMultigrid {
 public:
  /// The fine operator on a w×h grid in the padded layout (pw = w + 2): the blocks d11, d12,
  /// d22, and the edge weights g to the right (er) and below (ed), all 0 on the ghosts; alpha
  /// multiplies the weights; unit_weights: every g inside the grid is 1 (er, ed are then read
  /// only to coarsen). The arrays are borrowed, not copied: they must outlive every Apply.
  /// Reuses the buffers of a previous Build.
  void Build(int w, int h, const float* d11, const float* d12, const float* d22, const float* er,
             const float* ed, float alpha, bool unit_weights);
  /// z = B·r, one V-cycle (B ≈ A⁻¹, symmetric positive definite); r and z are 2·plane long,
  /// ghosts of z are 0.
  void Apply(const float* r, float* z);
  int levels() const { return static_cast<int>(levels_.size()); }

 private:
  struct Level {
    int w = 0, h = 0;
    std::ptrdiff_t pw = 0;
    std::size_t plane = 0;
    /// The operator: borrowed on the finest grid, own_* on the coarser ones.
    struct Operator {
      const float* d11 = nullptr;
      const float* d12 = nullptr;
      const float* d22 = nullptr;
      const float* er = nullptr;
      const float* ed = nullptr;
      float weight_scale = 1.0f;  ///< multiplies er, ed (α on the finest grid)
      bool unit_weights = false;
    } op;
    std::vector<float> own_d11, own_d12, own_d22, own_er, own_ed;
    /// Sets w, h and the padded row pitch and plane size.
    void SetGrid(int width, int height);
    std::vector<float> s11, s12, s22;  ///< ω·D⁻¹, the smoother
    /// Right-hand side and correction (2·plane; unused on the finest grid, whose vectors are
    /// Apply's).
    std::vector<float> r, e;
    /// The residual: 2·plane on the coarsest grid; on the others a few padded rows per range of
    /// rows of Cycle's passes. Emptied by Build, grown by Cycle, 0 wherever Cycle never wrote.
    std::vector<float> t;
  };
  void Coarsen(const Level& fine, Level& coarse);
  /// e = the V-cycle from grid k down applied to r (both 2·plane of grid k).
  void Cycle(std::size_t k, const float* r, float* e);
  std::vector<Level> levels_;
};

}  // namespace fbn::nav
