#pragma once
/// @file
/// Our dense flow (paper section 2.2): the Lucas–Kanade data term of eq. 2.2 with a Gaussian
/// window plus Horn–Schunck smoothness, i.e. the combined local–global (CLG) model of Bruhn,
/// Weickert and Schnörr ("Lucas/Kanade meets Horn/Schunck", IJCV 2005), solved coarse to fine
/// with warping and conjugate gradients. docs/flow.md derives every equation below.
///
/// Per pyramid level, with image 2 warped by the current flow w = (u, v) and linearised around
/// it, the increment dw = (du, dv) minimises
///
///     E(dw) = Σ_x [ dwᵀ J_ρ dw + 2 dwᵀ b_ρ + c_ρ ] + α Σ_edges ‖(w + dw)_i − (w + dw)_j‖²
///
/// with the smoothed structure tensor J_ρ = K_ρ * (∇I ∇Iᵀ), b_ρ = K_ρ * (∇I I_t) (eq. 2.2: the
/// Gaussian window W² = K_ρ), I_t = I₂(x + w) − I₁(x), and the edges the 4-neighbour pairs (the
/// forward differences of |∇u|² + |∇v|²). Its Euler–Lagrange equations are the sparse SPD
/// system
///
///     (J_ρ + α L) dw = −b_ρ − α L w                                   (per component pair)
///
/// with L the graph Laplacian of the pixel grid (Neumann boundary): (L x)_i = Σ_j∈N(i) (x_i − x_j);
/// with robust or image-driven smoothness (smoothness_epsilon, image_edge_contrast) each edge
/// carries a weight g_ij > 0 and L is the weighted Laplacian Σ_j g_ij (x_i − x_j), still SPD.
/// It is solved by conjugate gradients preconditioned by one multigrid V-cycle (ClgMultigrid,
/// nav/clg_multigrid.h) or by the 2×2 diagonal block of each pixel.
/// Intensities are used on a 0…1 scale (grey level / 255), so α is in (1/255 grey levels)².

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nav/clg_multigrid.h"
#include "nav/flow.h"

namespace fbn::nav {

/// The preconditioner of the CG (docs/flow.md, "Solver").
enum class ClgPreconditioner {
  kBlockJacobi,  ///< the inverse of each pixel's 2×2 diagonal block
  kMultigrid,    ///< one V-cycle of ClgMultigrid
};

struct LkHsFlowOptions {
  /// Most pyramid levels (1: no pyramid). Levels whose shorter side would fall below
  /// kMinPyramidSide_px are not built.
  int pyramid_levels = 5;
  /// With an initial guess (a prior), no level narrower than this is built, px (0: no such
  /// limit). The coarse levels exist for displacements larger than a level's reach; a guess has
  /// taken those out already (the floor prior leaves the obstacles' parallax, a few pixels), and
  /// on coarse levels the smoothness blends textureless surfaces with whatever stands in front of
  /// them. At 320×240 this leaves 3 levels (320, 160, 80 px wide), at 640×480 4.
  int guided_min_level_width_px = 80;
  /// The finest level solved (0: full resolution); the flow of that level is upsampled to the
  /// image size (bilinear), as DIS does with its finest scale.
  int finest_level = 0;
  /// Size ratio between successive levels, in (0, 1).
  double scale_factor = 0.5;
  /// ρ: σ of the Gaussian window K_ρ of eq. 2.2 (the structure tensor's integration scale), px.
  /// 0 gives the pure Horn–Schunck data term.
  double window_sigma_px = 1.0;
  /// α: weight of the Horn–Schunck smoothness, in (grey/255)². Must be positive.
  double smoothness = 0.006;
  /// ε of a robust (Charbonnier) smoothness penalty on flow differences, px; 0: quadratic, the
  /// paper's Horn–Schunck. With ε > 0 the edges are reweighted each warp (lagged IRLS), so flow
  /// edges at motion boundaries cost less. The default, 0.01 px, is close to total variation:
  /// the flow of a textureless wall is not dragged up to that of the box in front of it.
  double smoothness_epsilon = 0.01;
  /// c: contrast of the image-driven (anisotropic, joint-bilateral) smoothness weights, on the
  /// 0…1 intensity scale; 0: off (every edge weighs 1). With c > 0 the smoothness term of the
  /// edge (i, j) on each level is multiplied by the fixed weight
  ///
  ///     g_ij = max(image_edge_min_weight, exp(−(|I₁,i − I₁,j| / c)²))
  ///
  /// of that level's first image (pre-smoothed, as the pyramid holds it), so flow, and the depth
  /// made from it, does not diffuse across intensity edges, which is where obstacle outlines
  /// lie. The system stays SPD (weights > 0); the energy (FlowEnergy) carries the same g_ij.
  double image_edge_contrast = 0.0;
  /// The least weight g_ij, in (0, 1]: keeps every region coupled to its surroundings (a
  /// textureless face gets its flow from its outline) and bounds the multigrid's conditioning.
  double image_edge_min_weight = 0.05;
  /// Linearise–solve–update rounds per level (each re-warps image 2 by the current flow).
  int warps_per_level = 1;
  /// CG stops when ‖b − A·dw‖ ≤ cg_tolerance·‖b‖ (relative residual) or after
  /// cg_max_iterations (cg_max_iterations_finest on the finest level solved, where the coarser
  /// levels have already found the smooth part of the flow).
  double cg_tolerance = 1e-3;
  int cg_max_iterations = 4;
  int cg_max_iterations_finest = 2;
  /// The CG's preconditioner.
  ClgPreconditioner cg_preconditioner = ClgPreconditioner::kMultigrid;
  /// σ of the Gaussian applied to both images before the pyramid is built, px (0: none).
  double presmoothing_sigma_px = 0.5;
  /// Side of a median filter applied to the flow after each level's last warp (Sun, Roth and
  /// Black, CVPR 2010; a heuristic that removes outliers the quadratic model lets through).
  /// 0 or 1: none; else 3 or 5 (OpenCV's float median takes no more). Off by default: the
  /// robust smoothness keeps the outliers out that the median was for (docs/flow.md).
  int median_filter_px = 0;
  /// Whether the median also runs on the finest level solved (false: the coarser levels have
  /// removed the outliers; with the former quadratic defaults at 320×240 it cost 10 % of the
  /// time for 0.003 px of mean EPE).
  bool median_on_finest_level = false;

  /// The settings the navigation's later stages were tuned with and run on (NavigatorOptions,
  /// the obstacle-map tests): the former defaults — quadratic Horn–Schunck smoothness
  /// α = 0.001, window ρ = 2 px, 5 levels whether or not a guess is given
  /// (guided_min_level_width_px = 0), CG 4 / 3 iterations, a 5×5 median on the coarser levels.
  /// The obstacle map's filling of textureless walls and the floor memory's thresholds lean on
  /// this flow's errors: with the defaults single_box's walls are left unknown (recall 0.58) and
  /// the closed loop met 8 rather than 10 of the suite's 14 scenes (docs/flow.md).
  static LkHsFlowOptions ForNavigation();

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("pyramid_levels", self.pyramid_levels);
    visit("guided_min_level_width_px", self.guided_min_level_width_px);
    visit("finest_level", self.finest_level);
    visit("scale_factor", self.scale_factor);
    visit("window_sigma_px", self.window_sigma_px);
    visit("smoothness", self.smoothness);
    visit("smoothness_epsilon", self.smoothness_epsilon);
    visit("image_edge_contrast", self.image_edge_contrast);
    visit("image_edge_min_weight", self.image_edge_min_weight);
    visit("warps_per_level", self.warps_per_level);
    visit("cg_tolerance", self.cg_tolerance);
    visit("cg_max_iterations", self.cg_max_iterations);
    visit("cg_max_iterations_finest", self.cg_max_iterations_finest);
    visit("cg_preconditioner", self.cg_preconditioner);
    visit("presmoothing_sigma_px", self.presmoothing_sigma_px);
    visit("median_filter_px", self.median_filter_px);
    visit("median_on_finest_level", self.median_on_finest_level);
  }

  /// Every invalid field with its value, one per line; empty when the options are usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

/// The shorter side below which no further pyramid level is built, px.
inline constexpr int kMinPyramidSide_px = 12;

/// What one warp did.
struct WarpReport {
  int level = 0;  ///< 0 = finest
  int warp = 0;
  int width_px = 0;
  int height_px = 0;
  int cg_iterations = 0;
  double cg_relative_residual = 0.0;
  /// The level's nonlinear energy (FlowEnergy) before and after the warp.
  double energy_before = 0.0;
  double energy_after = 0.0;
  /// The fraction of the CG increment taken: 1, ½, or 0 when both raised the energy.
  double step = 0.0;
};

struct LkHsFlowReport {
  std::vector<WarpReport> warps;  ///< coarsest level first, in the order solved
};

/// The buffers of SolveClgIncrement, kept between calls so that they are not allocated (and
/// faulted in) per warp; contents are scratch.
struct ClgWorkspace {
  std::vector<float> a11, a22, a12, i11, i12, i22, er, ed, b, x, r, z, p, q;
  /// Per-row (or per-block) float sums of the dot products, added in order afterwards.
  std::vector<float> partial_a, partial_b;
  ClgMultigrid multigrid;
};

class LkHsFlow final : public FlowEstimator {
 public:
  /// Throws std::invalid_argument if the options are invalid.
  explicit LkHsFlow(const LkHsFlowOptions& options = {});
  std::string name() const override { return "fbn"; }
  const LkHsFlowOptions& options() const { return options_; }
  /// The report of the last Compute.
  const LkHsFlowReport& last_report() const { return report_; }

 private:
  cv::Mat DoCompute(const cv::Mat& image1, const cv::Mat& image2,
                    const cv::Mat* initial_flow) override;
  LkHsFlowOptions options_;
  LkHsFlowReport report_;
  std::vector<ClgWorkspace> workspaces_;  ///< one per pyramid level, kept between calls
};

/// @name The building blocks of one warp, public for testing.
/// @{

/// The linear system of one warp: the smoothed structure tensor entries (J_ρ: j11, j12, j22;
/// b_ρ: j13, j23), the current flow (u, v) and α. All CV_32FC1 of one size, continuous.
struct ClgSystem {
  cv::Mat j11, j12, j22, j13, j23;
  cv::Mat u, v;
  double alpha = 0.0;
  /// Smoothness weight of the edge to the right / below each pixel (0 in the last column / row);
  /// empty: all 1 (Horn–Schunck). L is then the weighted Laplacian Σ_j g_ij (x_i − x_j).
  cv::Mat edge_right, edge_down;
};

/// Fixed weights of the 4-neighbour edges: to the right of / below each pixel (0 in the last
/// column / row), CV_32FC1; both empty: all 1.
struct EdgeWeights {
  cv::Mat right, down;
  bool empty() const { return right.empty(); }
};

/// The image-driven weights g_ij = max(min_weight, exp(−(|I_i − I_j| / contrast)²)) of image
/// (CV_32FC1, 0…1 scale) for contrast > 0 (LkHsFlowOptions::image_edge_contrast); empty for
/// contrast = 0.
EdgeWeights ImageEdgeWeights(const cv::Mat& image, double contrast, double min_weight);

/// Builds the system for images on a 0…1 scale (CV_32FC1): image2_warped = I₂(x + w), valid
/// (CV_8UC1) non-zero where x + w lies inside image 2; the data term is dropped elsewhere.
/// Derivatives: the 5-point stencil (−1, 8, 0, −8, 1)/12 on the mean of I₁ and the warped I₂;
/// K_ρ is truncated at 3ρ. With smoothness_epsilon = ε > 0 the edges get the lagged IRLS weights
/// ψ'(‖w_i − w_j‖²) = ε/√(‖w_i − w_j‖² + ε²) of the current flow (Charbonnier smoothness,
/// FlowEnergy); non-empty image_weights g multiply every edge's weight (g_ij alone for ε = 0).
ClgSystem BuildClgSystem(const cv::Mat& image1, const cv::Mat& image2_warped, const cv::Mat& valid,
                         const cv::Mat& u, const cv::Mat& v, double window_sigma_px, double alpha,
                         double smoothness_epsilon = 0.0, const EdgeWeights& image_weights = {});

/// A·(du, dv) = (J_ρ + α L)(du, dv), into out_u, out_v (allocated CV_32FC1).
void ApplyClgOperator(const ClgSystem& system, const cv::Mat& du, const cv::Mat& dv, cv::Mat& out_u,
                      cv::Mat& out_v);

/// The right-hand side −b_ρ − α L w.
void ClgRightHandSide(const ClgSystem& system, cv::Mat& rhs_u, cv::Mat& rhs_v);

struct CgResult {
  int iterations = 0;
  double relative_residual = 0.0;  ///< ‖rhs − A·dw‖ / ‖rhs‖ as CG tracks it (0 if rhs = 0)
  /// With record_model_energy: ½ dwᵀA dw − rhsᵀdw after each iteration (index 0: dw = 0).
  std::vector<double> model_energy;
};

/// Solves A·dw = rhs by preconditioned CG from dw = 0; writes du, dv (CV_32FC1).
/// workspace: reused buffers (nullptr: local ones).
CgResult SolveClgIncrement(const ClgSystem& system, double tolerance, int max_iterations,
                           cv::Mat& du, cv::Mat& dv, bool record_model_energy = false,
                           ClgWorkspace* workspace = nullptr,
                           ClgPreconditioner preconditioner = ClgPreconditioner::kBlockJacobi);

/// The nonlinear energy of flow (CV_32FC2) on images on a 0…1 scale: Σ (I₂(x + w) − I₁)² over
/// pixels whose x + w lies inside image 2, plus α Σ_edges g_ij ‖w_i − w_j‖² (g_ij = 1 for empty
/// image_weights, else those of ImageEdgeWeights).
/// With smoothness_epsilon = ε > 0 the smoothness is α Σ_edges g_ij ψ(‖w_i − w_j‖²) with the
/// Charbonnier ψ(s²) = 2ε²(√(1 + s²/ε²) − 1) (≈ s² for s ≪ ε, ≈ 2ε·s beyond).
/// This is what LkHsFlow's safeguard evaluates per level (WarpReport) on the level's images.
double FlowEnergy(const cv::Mat& image1, const cv::Mat& image2, const cv::Mat& flow, double alpha,
                  double smoothness_epsilon = 0.0, const EdgeWeights& image_weights = {});
/// @}

}  // namespace fbn::nav
