#include "nav/lk_hs_flow.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "nav/row_ranges.h"

namespace fbn::nav {
namespace {

/// Grey levels 0…255 → the 0…1 scale of the model.
constexpr double kGreyScale = 1.0 / 255.0;

/// σ of the anti-alias Gaussian before resampling by a factor η: the σ that turns the
/// remaining image blur of ~0.6 px into 0.6/η px.
constexpr double kPyramidBlurBase_px = 0.6;

cv::Mat ToUnitFloat(const cv::Mat& image) {
  cv::Mat out;
  image.convertTo(out, CV_32F, kGreyScale);
  return out;
}

/// The 5-point first-derivative stencil of Bruhn et al.
cv::Mat DerivativeKernelX() {
  return (cv::Mat_<float>(1, 5) << 1.0f / 12, -8.0f / 12, 0.0f, 8.0f / 12, -1.0f / 12);
}

void Derivatives(const cv::Mat& image, cv::Mat& dx, cv::Mat& dy) {
  const cv::Mat kx = DerivativeKernelX();
  const cv::Mat ky = kx.t();
  dx.create(image.size(), CV_32F);
  dy.create(image.size(), CV_32F);
  // filter2D correlates: out(k) = Σ kernel(j)·in(k + j − 2), so this is (I(k−2) − 8 I(k−1) +
  // 8 I(k+1) − I(k+2))/12.
  ForRowRanges(image.rows, image.cols, [&](const cv::Range& rows) {
    cv::Mat dx_rows = dx.rowRange(rows), dy_rows = dy.rowRange(rows);
    cv::filter2D(image.rowRange(rows), dx_rows, CV_32F, kx, cv::Point(-1, -1), 0.0,
                 cv::BORDER_REPLICATE);
    cv::filter2D(image.rowRange(rows), dy_rows, CV_32F, ky, cv::Point(-1, -1), 0.0,
                 cv::BORDER_REPLICATE);
  });
}

/// Gaussian kernels are truncated at this many σ (OpenCV's default for float images is 4).
constexpr double kGaussianSupport_sigma = 3.0;

/// m smoothed by a Gaussian of σ = sigma_px, or m itself for sigma_px ≤ 0. in_place: m may be
/// overwritten (the result is then m where the filter runs in one piece, which saves a buffer).
cv::Mat Gaussian(const cv::Mat& m, double sigma_px, bool in_place = false) {
  if (sigma_px <= 0.0) return m;
  const int side = 2 * static_cast<int>(std::ceil(kGaussianSupport_sigma * sigma_px)) + 1;
  const std::size_t pixels = static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.cols);
  if (in_place && (pixels < kParallelMinPixels || cv::getNumThreads() <= 1)) {
    cv::Mat out = m;
    cv::GaussianBlur(out, out, cv::Size(side, side), sigma_px, sigma_px, cv::BORDER_REPLICATE);
    return out;
  }
  cv::Mat out(m.size(), m.type());
  ForRowRanges(m.rows, m.cols, [&](const cv::Range& rows) {
    cv::Mat out_rows = out.rowRange(rows);
    cv::GaussianBlur(m.rowRange(rows), out_rows, cv::Size(side, side), sigma_px, sigma_px,
                     cv::BORDER_REPLICATE);
  });
  return out;
}

/// ok[k] = 1 where (x[k], y[k]) lies in [0, x_max] × [0, y_max], else 0 (restrict pointers: the
/// byte stores may not alias the coordinates, so the loop vectorises).
void InsideMask(const float* __restrict x, const float* __restrict y, int n, float x_max,
                float y_max, unsigned char* __restrict ok) {
  for (int k = 0; k < n; ++k) {
    ok[k] = static_cast<unsigned char>((x[k] >= 0.0f) & (x[k] <= x_max) & (y[k] >= 0.0f) &
                                       (y[k] <= y_max));
  }
}

/// Image 2 sampled at x + w (bilinear) and the mask of pixels whose x + w lies inside.
void Warp(const cv::Mat& image2, const cv::Mat& u, const cv::Mat& v, cv::Mat& warped,
          cv::Mat& valid) {
  const int w = image2.cols, h = image2.rows;
  cv::Mat map_x(h, w, CV_32FC1), map_y(h, w, CV_32FC1);
  valid.create(h, w, CV_8UC1);
  warped.create(h, w, image2.type());
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    for (int l = rows.start; l < rows.end; ++l) {
      const float* pu = u.ptr<float>(l);
      const float* pv = v.ptr<float>(l);
      float* mx = map_x.ptr<float>(l);
      float* my = map_y.ptr<float>(l);
      unsigned char* ok = valid.ptr<unsigned char>(l);
      const float y = static_cast<float>(l);
      const float x_max = static_cast<float>(w - 1), y_max = static_cast<float>(h - 1);
      // Separate loops, each of which vectorises.
      for (int k = 0; k < w; ++k) mx[k] = static_cast<float>(k) + pu[k];
      for (int k = 0; k < w; ++k) my[k] = y + pv[k];
      InsideMask(mx, my, w, x_max, y_max, ok);
    }
    cv::Mat warped_rows = warped.rowRange(rows);
    cv::remap(image2, warped_rows, map_x.rowRange(rows), map_y.rowRange(rows), cv::INTER_LINEAR,
              cv::BORDER_REPLICATE);
  });
}

/// Σ over 4-neighbour edges of g_ij ψ(‖w_i − w_j‖²): ψ(s²) = 2ε²(√(1 + s²/ε²) − 1) for ε > 0,
/// s² for ε = 0; g_ij = 1 for empty weights.
double EdgeSum(const cv::Mat& u, const cv::Mat& v, double epsilon, const EdgeWeights& g) {
  using Row = Eigen::Map<const Eigen::ArrayXf>;
  using OutRow = Eigen::Map<Eigen::ArrayXf>;
  const int w = u.cols, h = u.rows;
  const float e2 = static_cast<float>(epsilon * epsilon);
  // d2 ← ψ(d2) in place.
  const auto psi = [&](OutRow d2) {
    if (epsilon > 0.0) d2 = 2.0f * e2 * ((1.0f + d2 / e2).sqrt() - 1.0f);
  };
  // Per row the float sums across and down, added into a double in row order below.
  std::vector<float> sums(2 * static_cast<std::size_t>(h), 0.0f);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    std::vector<float> scratch(static_cast<std::size_t>(w));
    for (int l = rows.start; l < rows.end; ++l) {
      float* row_sums = sums.data() + 2 * static_cast<std::size_t>(l);
      const Row pu(u.ptr<float>(l), w), pv(v.ptr<float>(l), w);
      OutRow dr(scratch.data(), w - 1);
      dr = (pu.tail(w - 1) - pu.head(w - 1)).square() + (pv.tail(w - 1) - pv.head(w - 1)).square();
      psi(dr);
      row_sums[0] = g.empty() ? dr.sum() : (dr * Row(g.right.ptr<float>(l), w - 1)).sum();
      if (l + 1 < h) {
        const Row bu(u.ptr<float>(l + 1), w), bv(v.ptr<float>(l + 1), w);
        OutRow dd(scratch.data(), w);
        dd = (bu - pu).square() + (bv - pv).square();
        psi(dd);
        row_sums[1] = g.empty() ? dd.sum() : (dd * Row(g.down.ptr<float>(l), w)).sum();
      }
    }
  });
  double sum = 0.0;
  for (int l = 0; l < h; ++l) {
    sum += static_cast<double>(sums[2 * static_cast<std::size_t>(l)]);
    if (l + 1 < h) sum += static_cast<double>(sums[2 * static_cast<std::size_t>(l) + 1]);
  }
  return sum;
}

/// out = L·x for the grid Laplacian with Neumann boundary, x interleaved (u, v) per pixel.
/// Adds alpha·L·x to out (out must hold the data part already).
void AddLaplacian(const float* x, float* out, int w, int h, float alpha, const float* right,
                  const float* down) {
  for (int l = 0; l < h; ++l) {
    for (int k = 0; k < w; ++k) {
      const int c = l * w + k;
      const int i = 2 * c;
      const float wl = k > 0 ? (right != nullptr ? right[c - 1] : 1.0f) : 0.0f;
      const float wr = k + 1 < w ? (right != nullptr ? right[c] : 1.0f) : 0.0f;
      const float wu = l > 0 ? (down != nullptr ? down[c - w] : 1.0f) : 0.0f;
      const float wd = l + 1 < h ? (down != nullptr ? down[c] : 1.0f) : 0.0f;
      float su = 0.0f, sv = 0.0f;
      if (k > 0) {
        su += wl * x[i - 2];
        sv += wl * x[i - 1];
      }
      if (k + 1 < w) {
        su += wr * x[i + 2];
        sv += wr * x[i + 3];
      }
      if (l > 0) {
        su += wu * x[i - 2 * w];
        sv += wu * x[i - 2 * w + 1];
      }
      if (l + 1 < h) {
        su += wd * x[i + 2 * w];
        sv += wd * x[i + 2 * w + 1];
      }
      const float deg = wl + wr + wu + wd;
      out[i] += alpha * (deg * x[i] - su);
      out[i + 1] += alpha * (deg * x[i + 1] - sv);
    }
  }
}

const float* EdgeWeightsOrNull(const cv::Mat& m) { return m.empty() ? nullptr : m.ptr<float>(); }

/// out[k] = g[k]·ε/√(d² + ε²) with d² = (bu[k] − au[k])² + (bv[k] − av[k])² for k < n (g[k] = 1
/// for g = nullptr): the weights of n edges from pixels a to pixels b. The reciprocal square
/// root is Eigen's (vectorised, a few ulp).
void RobustEdgeWeights(const float* __restrict au, const float* __restrict av,
                       const float* __restrict bu, const float* __restrict bv,
                       const float* __restrict g, int n, float e, float e2, float* __restrict out) {
  for (int k = 0; k < n; ++k) {
    const float du = bu[k] - au[k], dv = bv[k] - av[k];
    out[k] = du * du + dv * dv + e2;
  }
  Eigen::Map<Eigen::ArrayXf> weights(out, n);
  if (g == nullptr) {
    weights = e * weights.rsqrt();
  } else {
    weights = e * weights.rsqrt() * Eigen::Map<const Eigen::ArrayXf>(g, n);
  }
}

/// Robust-smoothness edge weights ψ'(d²) = ε/√(d² + ε²) of the flow (u, v), d² = ‖w_i − w_j‖²,
/// for the edge to the right (0 in the last column) and the edge below (0 in the last row),
/// times the image weights g (none if empty).
void SmoothnessWeights(const cv::Mat& u, const cv::Mat& v, double epsilon, const EdgeWeights& g,
                       cv::Mat& right, cv::Mat& down) {
  const int w = u.cols, h = u.rows;
  right = cv::Mat::zeros(h, w, CV_32FC1);
  down = cv::Mat::zeros(h, w, CV_32FC1);
  const float e2 = static_cast<float>(epsilon * epsilon), e = static_cast<float>(epsilon);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    for (int l = rows.start; l < rows.end; ++l) {
      const float* pu = u.ptr<float>(l);
      const float* pv = v.ptr<float>(l);
      const float* gr = g.empty() ? nullptr : g.right.ptr<float>(l);
      RobustEdgeWeights(pu, pv, pu + 1, pv + 1, gr, w - 1, e, e2, right.ptr<float>(l));
      if (l + 1 < h) {
        const float* gd = g.empty() ? nullptr : g.down.ptr<float>(l);
        RobustEdgeWeights(pu, pv, u.ptr<float>(l + 1), v.ptr<float>(l + 1), gd, w, e, e2,
                          down.ptr<float>(l));
      }
    }
  });
}

/// The matrix-free operator on interleaved vectors.
class ClgOperator {
 public:
  explicit ClgOperator(const ClgSystem& s)
      : w_(s.j11.cols),
        h_(s.j11.rows),
        alpha_(static_cast<float>(s.alpha)),
        j11_(s.j11.ptr<float>()),
        j12_(s.j12.ptr<float>()),
        j22_(s.j22.ptr<float>()),
        right_(EdgeWeightsOrNull(s.edge_right)),
        down_(EdgeWeightsOrNull(s.edge_down)) {}

  void Apply(const float* x, float* out) const {
    const int n = w_ * h_;
    for (int i = 0; i < n; ++i) {
      out[2 * i] = j11_[i] * x[2 * i] + j12_[i] * x[2 * i + 1];
      out[2 * i + 1] = j12_[i] * x[2 * i] + j22_[i] * x[2 * i + 1];
    }
    AddLaplacian(x, out, w_, h_, alpha_, right_, down_);
  }

 private:
  int w_, h_;
  float alpha_;
  const float* j11_;
  const float* j12_;
  const float* j22_;
  const float* right_;
  const float* down_;
};

std::vector<float> Interleave(const cv::Mat& a, const cv::Mat& b) {
  std::vector<float> out(2 * a.total());
  const float* pa = a.ptr<float>();
  const float* pb = b.ptr<float>();
  for (std::size_t i = 0; i < a.total(); ++i) {
    out[2 * i] = pa[i];
    out[2 * i + 1] = pb[i];
  }
  return out;
}

void Deinterleave(const std::vector<float>& x, int w, int h, cv::Mat& a, cv::Mat& b) {
  a.create(h, w, CV_32FC1);
  b.create(h, w, CV_32FC1);
  float* pa = a.ptr<float>();
  float* pb = b.ptr<float>();
  for (std::size_t i = 0; i < a.total(); ++i) {
    pa[i] = x[2 * i];
    pb[i] = x[2 * i + 1];
  }
}

/// The smallest step fraction the safeguard tries before rejecting a warp's increment.
constexpr double kMinStep = 0.5;

/// Resizes a flow field (two CV_32FC1) to size, scaling the components with the size ratio.
void ResizeFlow(cv::Mat& u, cv::Mat& v, cv::Size size) {
  const double sx = static_cast<double>(size.width) / u.cols;
  const double sy = static_cast<double>(size.height) / u.rows;
  const int interp = size.width < u.cols ? cv::INTER_AREA : cv::INTER_LINEAR;
  const auto resize = [&](cv::Mat& m, double scale) {
    cv::Mat resized;
    cv::resize(m, resized, size, 0, 0, interp);
    m = resized * scale;
  };
  SideBySide(
      static_cast<std::size_t>(size.area()), [&]() { resize(u, sx); }, [&]() { resize(v, sy); });
}

/// One row of q = A·p with unit edge weights (the zero ghosts of p drop missing neighbours).
void UnitRow(const float* __restrict pu, const float* __restrict pv, const float* __restrict d1,
             const float* __restrict d2, const float* __restrict o, float alpha, std::ptrdiff_t pw,
             int w, float* __restrict qu, float* __restrict qv) {
  for (int k = 0; k < w; ++k) {
    const float nu = pu[k - 1] + pu[k + 1] + pu[k - pw] + pu[k + pw];
    const float nv = pv[k - 1] + pv[k + 1] + pv[k - pw] + pv[k + pw];
    qu[k] = d1[k] * pu[k] + o[k] * pv[k] - alpha * nu;
    qv[k] = o[k] * pu[k] + d2[k] * pv[k] - alpha * nv;
  }
}

/// One row of q = A·p with edge weights wr (to the right) and wd (below).
void WeightedRow(const float* __restrict pu, const float* __restrict pv, const float* __restrict d1,
                 const float* __restrict d2, const float* __restrict o, const float* __restrict wr,
                 const float* __restrict wd, float alpha, std::ptrdiff_t pw, int w,
                 float* __restrict qu, float* __restrict qv) {
  for (int k = 0; k < w; ++k) {
    const float nu =
        wr[k - 1] * pu[k - 1] + wr[k] * pu[k + 1] + wd[k - pw] * pu[k - pw] + wd[k] * pu[k + pw];
    const float nv =
        wr[k - 1] * pv[k - 1] + wr[k] * pv[k + 1] + wd[k - pw] * pv[k - pw] + wd[k] * pv[k + pw];
    qu[k] = d1[k] * pu[k] + o[k] * pv[k] - alpha * nu;
    qv[k] = o[k] * pu[k] + d2[k] * pv[k] - alpha * nv;
  }
}

/// One row of the solver's system: the blocks a = J_ρ + α·deg (deg the weighted degree) and the
/// right-hand side b = −b_ρ − α L w, from the structure tensor rows, the flow w = (xu, xv) and
/// the edge weights wr (to the right) and wd (below), padded rows.
void SystemRow(const float* __restrict j11, const float* __restrict j12,
               const float* __restrict j22, const float* __restrict j13,
               const float* __restrict j23, const float* __restrict xu, const float* __restrict xv,
               const float* __restrict wr, const float* __restrict wd, float alpha,
               std::ptrdiff_t pw, int w, float* __restrict a11, float* __restrict a12,
               float* __restrict a22, float* __restrict bu, float* __restrict bv) {
  for (int k = 0; k < w; ++k) {
    const float deg = wr[k - 1] + wr[k] + wd[k - pw] + wd[k];
    const float lu = deg * xu[k] - (wr[k - 1] * xu[k - 1] + wr[k] * xu[k + 1] +
                                    wd[k - pw] * xu[k - pw] + wd[k] * xu[k + pw]);
    const float lv = deg * xv[k] - (wr[k - 1] * xv[k - 1] + wr[k] * xv[k + 1] +
                                    wd[k - pw] * xv[k - pw] + wd[k] * xv[k + pw]);
    bu[k] = -j13[k] - alpha * lu;
    bv[k] = -j23[k] - alpha * lv;
    a11[k] = j11[k] + alpha * deg;
    a12[k] = j12[k];
    a22[k] = j22[k] + alpha * deg;
  }
}

/// The inverses (i11, i12, i22) of n symmetric 2×2 blocks (a11, a12, a22), positive definite.
void InvertBlocks(const float* __restrict a11, const float* __restrict a12,
                  const float* __restrict a22, int n, float* __restrict i11, float* __restrict i12,
                  float* __restrict i22) {
  for (int k = 0; k < n; ++k) {
    const float inv_det = 1.0f / (a11[k] * a22[k] - a12[k] * a12[k]);
    i11[k] = a22[k] * inv_det;
    i12[k] = -a12[k] * inv_det;
    i22[k] = a11[k] * inv_det;
  }
}

/// v holds size zeros the first time; later calls of the same size keep its contents.
void FitZeros(std::vector<float>& v, std::size_t size) {
  if (v.size() != size) v.assign(size, 0.0f);
}

/// z = M⁻¹·r for n pixels of the block-Jacobi preconditioner (inverse blocks i11, i12, i22).
void BlockInverse(const float* __restrict i11, const float* __restrict i12,
                  const float* __restrict i22, const float* __restrict ru,
                  const float* __restrict rv, std::ptrdiff_t n, float* __restrict zu,
                  float* __restrict zv) {
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    zu[i] = i11[i] * ru[i] + i12[i] * rv[i];
    zv[i] = i12[i] * ru[i] + i22[i] * rv[i];
  }
}

}  // namespace

LkHsFlowOptions LkHsFlowOptions::ForNavigation() {
  LkHsFlowOptions o;
  o.pyramid_levels = 5;
  o.guided_min_level_width_px = 0;
  o.window_sigma_px = 2.0;
  o.smoothness = 0.001;
  o.smoothness_epsilon = 0.0;
  o.image_edge_contrast = 0.0;
  o.warps_per_level = 1;
  o.cg_max_iterations = 4;
  o.cg_max_iterations_finest = 3;
  o.median_filter_px = 5;
  o.median_on_finest_level = false;
  return o;
}

std::string LkHsFlowOptions::Problems() const {
  std::ostringstream out;
  if (pyramid_levels < 1) out << "pyramid_levels must be >= 1, is " << pyramid_levels << "\n";
  if (finest_level < 0) out << "finest_level must be >= 0, is " << finest_level << "\n";
  if (guided_min_level_width_px < 0) {
    out << "guided_min_level_width_px must be >= 0, is " << guided_min_level_width_px << "\n";
  }
  if (!(scale_factor > 0.0 && scale_factor < 1.0)) {
    out << "scale_factor must be in (0, 1), is " << scale_factor << "\n";
  }
  if (!(window_sigma_px >= 0.0) || !std::isfinite(window_sigma_px)) {
    out << "window_sigma_px must be finite and >= 0, is " << window_sigma_px << "\n";
  }
  if (!(smoothness > 0.0) || !std::isfinite(smoothness)) {
    out << "smoothness must be finite and > 0, is " << smoothness << "\n";
  }
  if (!(smoothness_epsilon >= 0.0) || !std::isfinite(smoothness_epsilon)) {
    out << "smoothness_epsilon must be finite and >= 0, is " << smoothness_epsilon << "\n";
  }
  if (!(image_edge_contrast >= 0.0) || !std::isfinite(image_edge_contrast)) {
    out << "image_edge_contrast must be finite and >= 0, is " << image_edge_contrast << "\n";
  }
  if (!(image_edge_min_weight > 0.0 && image_edge_min_weight <= 1.0)) {
    out << "image_edge_min_weight must be in (0, 1], is " << image_edge_min_weight << "\n";
  }
  if (warps_per_level < 1) out << "warps_per_level must be >= 1, is " << warps_per_level << "\n";
  if (!(cg_tolerance > 0.0 && cg_tolerance < 1.0)) {
    out << "cg_tolerance must be in (0, 1), is " << cg_tolerance << "\n";
  }
  if (cg_max_iterations < 1) {
    out << "cg_max_iterations must be >= 1, is " << cg_max_iterations << "\n";
  }
  if (cg_max_iterations_finest < 1) {
    out << "cg_max_iterations_finest must be >= 1, is " << cg_max_iterations_finest << "\n";
  }
  if (!(presmoothing_sigma_px >= 0.0) || !std::isfinite(presmoothing_sigma_px)) {
    out << "presmoothing_sigma_px must be finite and >= 0, is " << presmoothing_sigma_px << "\n";
  }
  if (!(median_filter_px == 0 || median_filter_px == 1 || median_filter_px == 3 ||
        median_filter_px == 5)) {
    out << "median_filter_px must be 0, 1, 3 or 5, is " << median_filter_px << "\n";
  }
  return out.str();
}

void LkHsFlowOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad LkHsFlowOptions:\n" + problems);
}

ClgSystem BuildClgSystem(const cv::Mat& image1, const cv::Mat& image2_warped, const cv::Mat& valid,
                         const cv::Mat& u, const cv::Mat& v, double window_sigma_px, double alpha,
                         double smoothness_epsilon, const EdgeWeights& image_weights) {
  const int w = image1.cols, h = image1.rows;
  cv::Mat mean(h, w, CV_32FC1);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    cv::Mat mean_rows = mean.rowRange(rows);
    cv::addWeighted(image1.rowRange(rows), 0.5, image2_warped.rowRange(rows), 0.5, 0.0, mean_rows);
  });
  cv::Mat ix, iy;
  Derivatives(mean, ix, iy);
  // The products ∇I ∇Iᵀ and ∇I I_t in one pass, 0 where x + w leaves image 2: (j11, j12, j22,
  // j13) interleaved, so that one Gaussian pass smooths all four, and j23.
  cv::Mat j4(h, w, CV_32FC4), j23(h, w, CV_32FC1);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    for (int l = rows.start; l < rows.end; ++l) {
      const float* __restrict i1 = image1.ptr<float>(l);
      const float* __restrict i2 = image2_warped.ptr<float>(l);
      const unsigned char* __restrict ok = valid.ptr<unsigned char>(l);
      const float* __restrict dx = ix.ptr<float>(l);
      const float* __restrict dy = iy.ptr<float>(l);
      float* __restrict out4 = j4.ptr<float>(l);
      float* __restrict out1 = j23.ptr<float>(l);
      for (int k = 0; k < w; ++k) {
        const float m = ok[k] != 0 ? 1.0f : 0.0f;
        const float gx = m * dx[k], gy = m * dy[k], gt = m * (i2[k] - i1[k]);
        out4[4 * k] = gx * gx;
        out4[4 * k + 1] = gx * gy;
        out4[4 * k + 2] = gy * gy;
        out4[4 * k + 3] = gx * gt;
        out1[k] = gy * gt;
      }
    }
  });
  j4 = Gaussian(j4, window_sigma_px, true);
  ClgSystem s;
  s.j23 = Gaussian(j23, window_sigma_px, true);
  cv::Mat planes[4];
  for (cv::Mat& plane : planes) plane.create(h, w, CV_32FC1);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    cv::Mat plane_rows[4];
    for (int c = 0; c < 4; ++c) plane_rows[c] = planes[c].rowRange(rows);
    cv::split(j4.rowRange(rows), plane_rows);
  });
  s.j11 = planes[0];
  s.j12 = planes[1];
  s.j22 = planes[2];
  s.j13 = planes[3];
  s.u = u.isContinuous() ? u : u.clone();
  s.v = v.isContinuous() ? v : v.clone();
  s.alpha = alpha;
  if (smoothness_epsilon > 0.0) {
    SmoothnessWeights(s.u, s.v, smoothness_epsilon, image_weights, s.edge_right, s.edge_down);
  } else if (!image_weights.empty()) {
    s.edge_right = image_weights.right;
    s.edge_down = image_weights.down;
  }
  return s;
}

void ApplyClgOperator(const ClgSystem& system, const cv::Mat& du, const cv::Mat& dv, cv::Mat& out_u,
                      cv::Mat& out_v) {
  const ClgOperator op(system);
  const std::vector<float> x = Interleave(du, dv);
  std::vector<float> y(x.size());
  op.Apply(x.data(), y.data());
  Deinterleave(y, du.cols, du.rows, out_u, out_v);
}

void ClgRightHandSide(const ClgSystem& system, cv::Mat& rhs_u, cv::Mat& rhs_v) {
  const int w = system.u.cols, h = system.u.rows;
  const std::vector<float> x = Interleave(system.u, system.v);
  std::vector<float> b = Interleave(system.j13, system.j23);
  for (float& e : b) e = -e;
  std::vector<float> lap(x.size(), 0.0f);
  AddLaplacian(x.data(), lap.data(), w, h, static_cast<float>(system.alpha),
               EdgeWeightsOrNull(system.edge_right), EdgeWeightsOrNull(system.edge_down));
  for (std::size_t i = 0; i < b.size(); ++i) b[i] -= lap[i];
  Deinterleave(b, w, h, rhs_u, rhs_v);
}

CgResult SolveClgIncrement(const ClgSystem& system, double tolerance, int max_iterations,
                           cv::Mat& du, cv::Mat& dv, bool record_model_energy,
                           ClgWorkspace* workspace, ClgPreconditioner preconditioner) {
  // The solver's own layout: a u plane then a v plane, each the grid padded by one ghost pixel
  // all round, in one vector. Ghosts hold 0 in every vector and coefficient, so the neighbour
  // sum of the Laplacian needs no branches (and vectorises), and the Neumann boundary comes from
  // the per-pixel degree folded into the diagonal. (ApplyClgOperator is the plain reference.)
  ClgWorkspace local;
  ClgWorkspace& ws = workspace != nullptr ? *workspace : local;
  const int w = system.u.cols, h = system.u.rows;
  const std::ptrdiff_t pw = w + 2;
  const std::size_t plane = static_cast<std::size_t>(pw) * (h + 2);
  const std::size_t n = 2 * plane;
  const auto at = [pw](int l) { return static_cast<std::size_t>((l + 1) * pw + 1); };
  const float alpha = static_cast<float>(system.alpha);
  // Per padded pixel: a11, a22 (the diagonal), a12, the inverse block (i11, i12, i22; block
  // Jacobi only), and the edge weights to the right and below (0 across the image border).
  // Buffers of a workspace used before at this size are not cleared: every pass below writes
  // the interior only, so their ghosts are still 0.
  const bool multigrid = preconditioner == ClgPreconditioner::kMultigrid;
  for (std::vector<float>* v : {&ws.a11, &ws.a22, &ws.a12, &ws.er, &ws.ed}) FitZeros(*v, plane);
  if (!multigrid) {
    for (std::vector<float>* v : {&ws.i11, &ws.i12, &ws.i22}) FitZeros(*v, plane);
  }
  for (std::vector<float>* v : {&ws.b, &ws.x, &ws.r, &ws.z, &ws.p, &ws.q}) FitZeros(*v, n);
  float* __restrict er = ws.er.data();
  float* __restrict ed = ws.ed.data();
  const bool weighted = !system.edge_right.empty() || !system.edge_down.empty();
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  // The current flow w in the padded layout (in x, zeroed again below), for b = −b_ρ − α L w.
  float* __restrict x = ws.x.data();
  ForRanges(h, pixels, [&](int l_begin, int l_end) {
    for (int l = l_begin; l < l_end; ++l) {
      float* er_row = er + at(l);
      float* ed_row = ed + at(l);
      const float* right = system.edge_right.empty() ? nullptr : system.edge_right.ptr<float>(l);
      const float* down = system.edge_down.empty() ? nullptr : system.edge_down.ptr<float>(l);
      for (int k = 0; k + 1 < w; ++k) er_row[k] = right != nullptr ? right[k] : 1.0f;
      if (l + 1 < h) {
        for (int k = 0; k < w; ++k) ed_row[k] = down != nullptr ? down[k] : 1.0f;
      }
      std::copy_n(system.u.ptr<float>(l), w, x + at(l));
      std::copy_n(system.v.ptr<float>(l), w, x + plane + at(l));
    }
  });
  // The blocks, b, and r = b (the residual of dw = 0).
  ForRanges(h, pixels, [&](int l_begin, int l_end) {
    for (int l = l_begin; l < l_end; ++l) {
      const std::size_t i0 = at(l);
      float* bu = ws.b.data() + i0;
      float* bv = ws.b.data() + plane + i0;
      SystemRow(system.j11.ptr<float>(l), system.j12.ptr<float>(l), system.j22.ptr<float>(l),
                system.j13.ptr<float>(l), system.j23.ptr<float>(l), x + i0, x + plane + i0, er + i0,
                ed + i0, alpha, pw, w, ws.a11.data() + i0, ws.a12.data() + i0, ws.a22.data() + i0,
                bu, bv);
      std::copy_n(bu, w, ws.r.data() + i0);
      std::copy_n(bv, w, ws.r.data() + plane + i0);
    }
  });
  ForRanges(h, pixels, [&](int l_begin, int l_end) {
    for (int l = l_begin; l < l_end; ++l) {
      std::fill_n(x + at(l), w, 0.0f);
      std::fill_n(x + plane + at(l), w, 0.0f);
    }
  });
  const auto set_up_preconditioner = [&]() {
    if (multigrid) {
      ws.multigrid.Build(w, h, ws.a11.data(), ws.a12.data(), ws.a22.data(), er, ed, alpha,
                         !weighted);
      return;
    }
    ForRanges(h, pixels, [&](int l_begin, int l_end) {
      for (int l = l_begin; l < l_end; ++l) {
        const std::size_t i0 = at(l);
        InvertBlocks(ws.a11.data() + i0, ws.a12.data() + i0, ws.a22.data() + i0, w,
                     ws.i11.data() + i0, ws.i12.data() + i0, ws.i22.data() + i0);
      }
    });
  };
  set_up_preconditioner();
  const std::vector<float>& b = ws.b;
  float* __restrict r = ws.r.data();
  float* __restrict z = ws.z.data();
  float* __restrict p = ws.p.data();
  float* __restrict q = ws.q.data();
  const float* __restrict i11 = ws.i11.data();
  const float* __restrict i12 = ws.i12.data();
  const float* __restrict i22 = ws.i22.data();
  using ConstRow = Eigen::Map<const Eigen::VectorXf>;
  using Row = Eigen::Map<Eigen::VectorXf>;
  // The dot products are float sums per row (or per block of update_x_r_z) added into a double
  // in order: the partial sums are kept per row, so the ranges of a parallel pass may run in any
  // order and the result is the serial one.
  constexpr std::size_t kBlock = 512;
  const std::size_t blocks = (plane + kBlock - 1) / kBlock;
  FitZeros(ws.partial_a, std::max(static_cast<std::size_t>(h), blocks));
  FitZeros(ws.partial_b, blocks);
  float* partial_a = ws.partial_a.data();
  float* partial_b = ws.partial_b.data();
  // p ← z + β·p on padded row l of both planes (β = 0: p ← z).
  const auto update_p = [&](int l, float beta) {
    const std::size_t i0 = at(l);
    for (const std::size_t o : {i0, plane + i0}) {
      Row(p + o, w) = ConstRow(z + o, w) + beta * ConstRow(p + o, w);
    }
  };
  // q = A·p on rows [l_begin, l_end), p·q of each row into partial_a; p is updated one row
  // ahead of q, so the rows l_begin and l_end − 1 of p must have been updated already (a range
  // reads p one row beyond each end, which its neighbours update).
  const auto apply_rows = [&](int l_begin, int l_end, float beta) {
    for (int l = l_begin; l < l_end; ++l) {
      if (l + 1 < l_end - 1) update_p(l + 1, beta);
      const std::size_t i0 = at(l);
      const float* pu = p + i0;
      const float* pv = p + plane + i0;
      float* qu = q + i0;
      float* qv = q + plane + i0;
      const float* d1 = ws.a11.data() + i0;
      const float* d2 = ws.a22.data() + i0;
      const float* o = ws.a12.data() + i0;
      if (weighted) {
        WeightedRow(pu, pv, d1, d2, o, er + i0, ed + i0, alpha, pw, w, qu, qv);
      } else {
        UnitRow(pu, pv, d1, d2, o, alpha, pw, w, qu, qv);
      }
      partial_a[l] = ConstRow(pu, w).dot(ConstRow(qu, w)) + ConstRow(pv, w).dot(ConstRow(qv, w));
    }
  };
  // p ← z + β·p and q = A·p; returns p·q. The rows that end the ranges are updated first, the
  // others by each range as it goes.
  const int apply_ranges =
      pixels >= kParallelMinPixels ? std::min(h, cv::getNumThreads() * kRangesPerThread) : 1;
  const auto range_begin = [&](int i) {
    return static_cast<int>(static_cast<long long>(h) * i / apply_ranges);
  };
  const auto update_p_and_apply = [&](float beta) {
    for (int i = 0; i < apply_ranges; ++i) {
      const int l_begin = range_begin(i), l_end = range_begin(i + 1);
      if (l_end <= l_begin) continue;
      update_p(l_begin, beta);
      if (l_end - 1 > l_begin) update_p(l_end - 1, beta);
    }
    ForRanges(apply_ranges, pixels, [&](int i_begin, int i_end) {
      for (int i = i_begin; i < i_end; ++i) apply_rows(range_begin(i), range_begin(i + 1), beta);
    });
    double pq = 0.0;
    for (int l = 0; l < h; ++l) pq += static_cast<double>(partial_a[l]);
    return pq;
  };
  // x ← x + s·p, r ← r − s·q, z = M⁻¹·r, in blocks that stay in cache; returns (r·r, r·z).
  // last(r·r): whether no iteration follows (CG stops), so z and r·z are not needed; the
  // multigrid's V-cycle is then skipped (block Jacobi's z comes with the pass anyway).
  const auto update_x_r_z = [&](float step, const auto& last) {
    ForRanges(static_cast<int>(blocks), pixels, [&](int j_begin, int j_end) {
      for (int j = j_begin; j < j_end; ++j) {
        const std::size_t i0 = static_cast<std::size_t>(j) * kBlock;
        const Eigen::Index len = static_cast<Eigen::Index>(std::min(kBlock, plane - i0));
        for (const std::size_t o : {i0, plane + i0}) {
          Row(x + o, len) += step * ConstRow(p + o, len);
          Row(r + o, len) -= step * ConstRow(q + o, len);
        }
        const float* ru = r + i0;
        const float* rv = r + plane + i0;
        partial_a[j] = ConstRow(ru, len).squaredNorm() + ConstRow(rv, len).squaredNorm();
        if (multigrid) continue;
        float* zu = z + i0;
        float* zv = z + plane + i0;
        BlockInverse(i11 + i0, i12 + i0, i22 + i0, ru, rv, len, zu, zv);
        partial_b[j] =
            ConstRow(ru, len).dot(ConstRow(zu, len)) + ConstRow(rv, len).dot(ConstRow(zv, len));
      }
    });
    double rr = 0.0, rz = 0.0;
    for (std::size_t j = 0; j < blocks; ++j) {
      rr += static_cast<double>(partial_a[j]);
      if (!multigrid) rz += static_cast<double>(partial_b[j]);
    }
    if (multigrid && !last(rr)) {
      ws.multigrid.Apply(r, z);
      rz = static_cast<double>(
          ConstRow(r, static_cast<Eigen::Index>(n)).dot(ConstRow(z, static_cast<Eigen::Index>(n))));
    }
    return std::make_pair(rr, rz);
  };
  CgResult result;
  if (record_model_energy) result.model_energy.push_back(0.0);
  // The first pass leaves x = 0 and r = b, so its r·r is ‖b‖² (summed as every dot product here).
  const auto zero_rhs = [](double rr) { return !(rr > 0.0); };
  const auto [b_dot_b, rz0] = update_x_r_z(0.0f, zero_rhs);
  const double b_norm = std::sqrt(b_dot_b);
  int it = 0;
  double r_norm = b_norm;
  if (b_norm > 0.0) {
    double rz = rz0;
    float beta = 0.0f;
    while (it < max_iterations && r_norm > tolerance * b_norm) {
      const double pq = update_p_and_apply(beta);
      if (!(pq > 0.0)) break;
      const auto last = [&](double rr) {
        return it + 1 >= max_iterations || !(std::sqrt(rr) > tolerance * b_norm);
      };
      const auto [rr, rz_new] = update_x_r_z(static_cast<float>(rz / pq), last);
      r_norm = std::sqrt(rr);
      ++it;
      if (record_model_energy) {
        // ½xᵀAx − bᵀx = −½ xᵀ(b + r) with r = b − Ax.
        double e = 0.0;
        for (std::size_t i = 0; i < n; ++i) e += static_cast<double>(x[i]) * (b[i] + r[i]);
        result.model_energy.push_back(-0.5 * e);
      }
      beta = static_cast<float>(rz_new / rz);
      rz = rz_new;
    }
  }
  result.iterations = it;
  result.relative_residual = b_norm > 0.0 ? r_norm / b_norm : 0.0;
  du.create(h, w, CV_32FC1);
  dv.create(h, w, CV_32FC1);
  ForRanges(h, pixels, [&](int l_begin, int l_end) {
    for (int l = l_begin; l < l_end; ++l) {
      std::copy_n(x + at(l), w, du.ptr<float>(l));
      std::copy_n(x + plane + at(l), w, dv.ptr<float>(l));
    }
  });
  return result;
}

namespace {

/// FlowEnergy of the flow (u, v) given image 2 already warped by it (Warp), in one pass.
double WarpedFlowEnergy(const cv::Mat& image1, const cv::Mat& image2_warped, const cv::Mat& valid,
                        const cv::Mat& u, const cv::Mat& v, double alpha, double smoothness_epsilon,
                        const EdgeWeights& image_weights) {
  using Row = Eigen::Map<const Eigen::ArrayXf>;
  const int w = image1.cols, h = image1.rows;
  const bool plain = smoothness_epsilon <= 0.0 && image_weights.empty();
  // Per row the float sums: the data term, then u across, u down, v across, v down; added into
  // doubles in row order below, as one pass over the rows would.
  constexpr int kSums = 5;
  std::vector<float> sums(static_cast<std::size_t>(kSums) * static_cast<std::size_t>(h), 0.0f);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    std::vector<float> diff(static_cast<std::size_t>(w));
    for (int l = rows.start; l < rows.end; ++l) {
      float* row_sums = sums.data() + static_cast<std::size_t>(kSums) * static_cast<std::size_t>(l);
      const float* i1 = image1.ptr<float>(l);
      const float* i2 = image2_warped.ptr<float>(l);
      const unsigned char* ok = valid.ptr<unsigned char>(l);
      for (int k = 0; k < w; ++k)
        diff[static_cast<std::size_t>(k)] = ok[k] != 0 ? i2[k] - i1[k] : 0.0f;
      row_sums[0] = Row(diff.data(), w).square().sum();
      if (!plain) continue;
      int c = 1;
      for (const cv::Mat* m : {&u, &v}) {
        const Row row(m->ptr<float>(l), w);
        row_sums[c++] = (row.tail(w - 1) - row.head(w - 1)).square().sum();
        if (l + 1 < h) row_sums[c] = (Row(m->ptr<float>(l + 1), w) - row).square().sum();
        ++c;
      }
    }
  });
  double data = 0.0, smooth = 0.0;
  for (int l = 0; l < h; ++l) {
    const float* row_sums =
        sums.data() + static_cast<std::size_t>(kSums) * static_cast<std::size_t>(l);
    data += static_cast<double>(row_sums[0]);
    if (!plain) continue;
    for (int c = 1; c < kSums; c += 2) {
      smooth += static_cast<double>(row_sums[c]);
      if (l + 1 < h) smooth += static_cast<double>(row_sums[c + 1]);
    }
  }
  if (!plain) smooth = EdgeSum(u, v, smoothness_epsilon, image_weights);
  return data + alpha * smooth;
}

}  // namespace

double FlowEnergy(const cv::Mat& image1, const cv::Mat& image2, const cv::Mat& flow, double alpha,
                  double smoothness_epsilon, const EdgeWeights& image_weights) {
  cv::Mat uv[2];
  cv::split(flow, uv);
  cv::Mat warped, valid;
  Warp(image2, uv[0], uv[1], warped, valid);
  return WarpedFlowEnergy(image1, warped, valid, uv[0], uv[1], alpha, smoothness_epsilon,
                          image_weights);
}

EdgeWeights ImageEdgeWeights(const cv::Mat& image, double contrast, double min_weight) {
  using Row = Eigen::Map<const Eigen::ArrayXf>;
  using OutRow = Eigen::Map<Eigen::ArrayXf>;
  EdgeWeights g;
  if (contrast <= 0.0) return g;
  const int w = image.cols, h = image.rows;
  g.right = cv::Mat::zeros(h, w, CV_32FC1);
  g.down = cv::Mat::zeros(h, w, CV_32FC1);
  const float scale = static_cast<float>(-1.0 / (contrast * contrast));
  const float least = static_cast<float>(min_weight);
  ForRowRanges(h, w, [&](const cv::Range& rows) {
    for (int l = rows.start; l < rows.end; ++l) {
      const Row row(image.ptr<float>(l), w);
      OutRow(g.right.ptr<float>(l), w - 1) =
          ((row.tail(w - 1) - row.head(w - 1)).square() * scale).exp().max(least);
      if (l + 1 < h) {
        OutRow(g.down.ptr<float>(l), w) =
            ((Row(image.ptr<float>(l + 1), w) - row).square() * scale).exp().max(least);
      }
    }
  });
  return g;
}

LkHsFlow::LkHsFlow(const LkHsFlowOptions& options) : options_(options) { options_.Validate(); }

cv::Mat LkHsFlow::DoCompute(const cv::Mat& image1, const cv::Mat& image2,
                            const cv::Mat* initial_flow) {
  report_ = {};
  const LkHsFlowOptions& o = options_;
  const double blur_px =
      kPyramidBlurBase_px * std::sqrt(1.0 / (o.scale_factor * o.scale_factor) - 1.0);
  // The two pyramids side by side (both images have one size, so one level count).
  const auto build_pyramid = [&](const cv::Mat& image, std::vector<cv::Mat>& pyr) {
    pyr = {Gaussian(ToUnitFloat(image), o.presmoothing_sigma_px, true)};
    for (int level = 1; level < o.pyramid_levels; ++level) {
      const cv::Size size(static_cast<int>(std::lround(pyr.back().cols * o.scale_factor)),
                          static_cast<int>(std::lround(pyr.back().rows * o.scale_factor)));
      if (std::min(size.width, size.height) < kMinPyramidSide_px) break;
      if (initial_flow != nullptr && size.width < o.guided_min_level_width_px) break;
      cv::Mat down;
      cv::resize(Gaussian(pyr.back(), blur_px), down, size, 0, 0, cv::INTER_LINEAR);
      pyr.push_back(down);
    }
  };
  std::vector<cv::Mat> pyr1, pyr2;
  SideBySide(
      image1.total(), [&]() { build_pyramid(image1, pyr1); },
      [&]() { build_pyramid(image2, pyr2); });
  const int levels = static_cast<int>(pyr1.size());
  cv::Mat u, v;
  if (initial_flow != nullptr) {
    cv::Mat uv[2];
    cv::split(*initial_flow, uv);
    cv::patchNaNs(uv[0], 0.0);
    cv::patchNaNs(uv[1], 0.0);
    u = uv[0];
    v = uv[1];
    ResizeFlow(u, v, pyr1.back().size());
  } else {
    u = cv::Mat::zeros(pyr1.back().size(), CV_32FC1);
    v = cv::Mat::zeros(pyr1.back().size(), CV_32FC1);
  }
  workspaces_.resize(static_cast<std::size_t>(levels));
  const int finest = std::min(options_.finest_level, levels - 1);
  for (int level = levels - 1; level >= finest; --level) {
    const cv::Mat& i1 = pyr1[static_cast<std::size_t>(level)];
    const cv::Mat& i2 = pyr2[static_cast<std::size_t>(level)];
    if (u.size() != i1.size()) ResizeFlow(u, v, i1.size());
    // Image 2 warped by the current flow: the next linearisation's and the energy's.
    const EdgeWeights image_weights =
        ImageEdgeWeights(i1, o.image_edge_contrast, o.image_edge_min_weight);
    cv::Mat warped, valid;
    Warp(i2, u, v, warped, valid);
    double energy = WarpedFlowEnergy(i1, warped, valid, u, v, o.smoothness, o.smoothness_epsilon,
                                     image_weights);
    for (int warp = 0; warp < o.warps_per_level; ++warp) {
      WarpReport rep;
      rep.level = level;
      rep.warp = warp;
      rep.width_px = i1.cols;
      rep.height_px = i1.rows;
      rep.energy_before = energy;
      const ClgSystem system = BuildClgSystem(i1, warped, valid, u, v, o.window_sigma_px,
                                              o.smoothness, o.smoothness_epsilon, image_weights);
      cv::Mat du, dv;
      const CgResult cg = SolveClgIncrement(
          system, o.cg_tolerance,
          level == finest ? o.cg_max_iterations_finest : o.cg_max_iterations, du, dv, false,
          &workspaces_[static_cast<std::size_t>(level)], o.cg_preconditioner);
      rep.cg_iterations = cg.iterations;
      rep.cg_relative_residual = cg.relative_residual;
      // Safeguard: take the full step, else half of it, else none, whichever first does not
      // raise the level's energy (the linearisation can overshoot near convergence).
      rep.step = 0.0;
      for (double step = 1.0; step >= kMinStep; step *= 0.5) {
        const bool median = o.median_filter_px > 1 && warp + 1 == o.warps_per_level &&
                            (level != finest || o.median_on_finest_level);
        cv::Mat cu, cv;
        const auto candidate = [&](const cv::Mat& m, const cv::Mat& dm, cv::Mat& out) {
          out = m + step * dm;
          if (median) cv::medianBlur(out, out, o.median_filter_px);
        };
        SideBySide(
            u.total(), [&]() { candidate(u, du, cu); }, [&]() { candidate(v, dv, cv); });
        cv::Mat c_warped, c_valid;
        Warp(i2, cu, cv, c_warped, c_valid);
        const double e = WarpedFlowEnergy(i1, c_warped, c_valid, cu, cv, o.smoothness,
                                          o.smoothness_epsilon, image_weights);
        if (e <= energy) {
          u = cu;
          v = cv;
          warped = c_warped;
          valid = c_valid;
          energy = e;
          rep.step = step;
          break;
        }
      }
      rep.energy_after = energy;
      report_.warps.push_back(rep);
    }
  }
  if (u.size() != pyr1[0].size()) ResizeFlow(u, v, pyr1[0].size());
  cv::Mat flow(u.size(), CV_32FC2);
  ForRowRanges(u.rows, u.cols, [&](const cv::Range& rows) {
    cv::Mat flow_rows = flow.rowRange(rows);
    cv::merge(std::vector<cv::Mat>{u.rowRange(rows), v.rowRange(rows)}, flow_rows);
  });
  return flow;
}

}  // namespace fbn::nav
