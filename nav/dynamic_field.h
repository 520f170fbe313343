#pragma once
/// @file
/// The dynamic (current-density) field of paper section 2.5.1, eq. 2.5–2.14.
///
/// A unit current enters at the source cell and leaves at the drain cell through a conductor
/// whose conductivity is the RCM ρ (planner.h: values in [0, 1], cells below
/// kBlockedConductivity insulate). With the potential φ (volts for a unit current of 1 A) the
/// field is E = −∇φ (eq. 2.5, with the sign chosen so that current runs down the potential),
/// J = ρE (eq. 2.6), ∇·J = S (eq. 2.7) with S = +1 at the source and −1 at the drain, and
/// ∇×(J/ρ) = 0 (eq. 2.8, 2.9).
///
/// Discretisation (finite volumes, staggered): φ lives at cell centres, the current as a flux
/// F on each face between two conducting 4-neighbours, F = w·(φ_i − φ_n) from cell i to cell n
/// with w the harmonic mean of their conductivities. Faces touching an obstacle cell or the grid
/// border carry no flux (insulation, a homogeneous Neumann condition): obstacle cells are not in
/// the system at all. Only the conducting cells 4-connected to the source are in the system;
/// when the drain is not among them there is no field (no_path). The system is singular up to a
/// constant, removed by pinning φ = 0 at the drain.
///
/// Two forms, one result:
///  - potential form (default): −∇·(ρ∇φ) = S, one SPD solve for φ by multigrid-preconditioned
///    CG (grid_laplacian_solver.h); curl-free by construction.
///  - least-squares form (the paper's): unknown face fluxes F; minimise
///      Σ_cells (∇·F − S)² + Σ_vertices (∇×(F/w))² + λ Σ (differences of neighbouring parallel
///      fluxes)²                                                                    (eq. 2.10)
///    The curl term is the circulation of F/w around each vertex whose four cells conduct. Its
///    normal equations (eq. 2.11–2.14) are SPD for λ > 0 and are solved by CG with an
///    incomplete-Cholesky preconditioner. φ is recovered by integrating F/w from the drain.

#include <vector>

#include <opencv2/core.hpp>

#include "nav/grid_laplacian_solver.h"
#include "nav/planner.h"

namespace fbn::nav {

enum class FieldForm { kPotential, kLeastSquares };

struct DynamicFieldOptions {
  FieldForm form = FieldForm::kPotential;
  double relative_tolerance = 1e-8;  ///< of the linear solve
  int max_iterations = 5000;         ///< potential form (multigrid PCG); mazes need hundreds
  int least_squares_max_iterations = 20000;
  double least_squares_tolerance = 1e-6;  ///< relative residual of the normal equations
  double smoothness_lambda = 1e-6;        ///< λ of eq. 2.10 (least-squares form)
  /// Least-squares form: start CG from the potential form's fluxes (then CG only corrects for
  /// λ and for circulation around holes); false starts from zero, as the paper does.
  bool least_squares_warm_start = true;
};

struct DynamicField {
  PlanStatus status = PlanStatus::kNoPath;  ///< kOk, kNoPath or kNotConverged
  cv::Mat in_field;   ///< CV_8UC1: 1 on the cells in the system (the source's conducting region)
  cv::Mat potential;  ///< CV_64FC1 φ in V for 1 A; 0 off the field, 0 at the drain
  cv::Mat flux_x;     ///< CV_64FC1 (y, x): current in A across face (x, y)–(x + 1, y), +x
  cv::Mat flux_y;     ///< CV_64FC1 (y, x): current in A across face (x, y)–(x, y + 1), +y
  cv::Mat current_x;  ///< CV_64FC1 cell-centred J_x: mean of the cell's two x-face fluxes
  cv::Mat current_y;  ///< CV_64FC1 cell-centred J_y
  int iterations = 0;
  double solver_relative_residual = 0.0;
};

/// Scratch buffers of SolveDynamicField, kept between solves so that a solve on a grid of the
/// size of the previous one allocates none of its grid-sized buffers (OpenCV's flood fill keeps a
/// small stack of its own). Holds no results; not thread-safe.
struct DynamicFieldWorkspace {
  GridLaplacian laplacian;  ///< the potential form's operator, drain pinned
  GridLaplacianSolver solver;
  std::vector<double> rhs, potential;  ///< flat y·width + x
};

/// Solves for the field. `conductivity` as in planner.h; source and drain conducting cells.
DynamicField SolveDynamicField(const cv::Mat& conductivity, GridCell source, GridCell drain,
                               const DynamicFieldOptions& options = {});

/// The same into `field`, reusing its matrices and the workspace's buffers (the result is
/// identical to the function above).
void SolveDynamicField(const cv::Mat& conductivity, GridCell source, GridCell drain,
                       const DynamicFieldOptions& options, DynamicFieldWorkspace& workspace,
                       DynamicField& field);

/// Checks of a solved field against eq. 2.7 and 2.9.
struct FieldDiagnostics {
  double divergence_relative_residual = 0.0;  ///< ‖∇·F − S‖₂ / ‖S‖₂ over the field's cells
  double max_curl_relative = 0.0;         ///< max |circulation of F/w| / median |F/w| over faces
  double source_current = 0.0;            ///< net current out of the source, A
  double drain_current = 0.0;             ///< net current into the drain, A
  double obstacle_to_free_current = 0.0;  ///< max |J| on obstacle cells / median |J| on free
};

FieldDiagnostics DiagnoseField(const DynamicField& field, const cv::Mat& conductivity,
                               GridCell source, GridCell drain);

}  // namespace fbn::nav
