#include "nav/dynamic_field.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <vector>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <opencv2/imgproc.hpp>

#include "nav/grid_laplacian_solver.h"

namespace fbn::nav {
namespace {

constexpr double kUnitCurrent_A = 1.0;

double FaceWeight(double rho_a, double rho_b) { return 2.0 * rho_a * rho_b / (rho_a + rho_b); }

// Marks of FillRegion's flood fill.
constexpr std::uint8_t kConductingMark = 255;
constexpr std::uint8_t kRegionMark = 1;

// region = 1 on the conducting cells 4-connected to `seed`, 0 elsewhere (all 0 when the seed does
// not conduct): the conducting mask, then OpenCV's scan-line flood fill from the seed.
void FillRegion(const cv::Mat& conductivity, GridCell seed, cv::Mat& region) {
  cv::compare(conductivity, kBlockedConductivity, region, cv::CMP_GE);  // 255 where conducting
  if (region.at<std::uint8_t>(seed.y, seed.x) != kConductingMark) {
    region.setTo(0);
    return;
  }
  constexpr int kFourConnected = 4;
  cv::floodFill(region, cv::Point(seed.x, seed.y), cv::Scalar(kRegionMark), nullptr, cv::Scalar(0),
                cv::Scalar(0), kFourConnected);
  cv::compare(region, kRegionMark, region, cv::CMP_EQ);  // 255 in the region
  cv::min(region, kRegionMark, region);
}

struct Faces {
  cv::Mat weight_x, weight_y;  // 0 where there is no face in the field
};

Faces FieldFaces(const cv::Mat& conductivity, const cv::Mat& region) {
  Faces f{cv::Mat::zeros(conductivity.size(), CV_64FC1),
          cv::Mat::zeros(conductivity.size(), CV_64FC1)};
  for (int y = 0; y < region.rows; ++y) {
    for (int x = 0; x < region.cols; ++x) {
      if (!region.at<std::uint8_t>(y, x)) continue;
      const double rho = conductivity.at<double>(y, x);
      if (x + 1 < region.cols && region.at<std::uint8_t>(y, x + 1)) {
        f.weight_x.at<double>(y, x) = FaceWeight(rho, conductivity.at<double>(y, x + 1));
      }
      if (y + 1 < region.rows && region.at<std::uint8_t>(y + 1, x)) {
        f.weight_y.at<double>(y, x) = FaceWeight(rho, conductivity.at<double>(y + 1, x));
      }
    }
  }
  return f;
}

void FillCellCurrents(DynamicField& field) {
  const cv::Size size = field.flux_x.size();
  field.current_x.create(size, CV_64FC1);
  field.current_y.create(size, CV_64FC1);
  for (int y = 0; y < size.height; ++y) {
    const double* fx = field.flux_x.ptr<double>(y);
    const double* fy = field.flux_y.ptr<double>(y);
    const double* fy_up = y > 0 ? field.flux_y.ptr<double>(y - 1) : nullptr;
    double* jx = field.current_x.ptr<double>(y);
    double* jy = field.current_y.ptr<double>(y);
    for (int x = 0; x < size.width; ++x) {
      jx[x] = 0.5 * ((x > 0 ? fx[x - 1] : 0.0) + fx[x]);
      jy[x] = 0.5 * ((fy_up ? fy_up[x] : 0.0) + fy[x]);
    }
  }
}

void SolvePotentialForm(const cv::Mat& conductivity, GridCell source, GridCell drain,
                        const DynamicFieldOptions& options, DynamicFieldWorkspace& workspace,
                        DynamicField& field) {
  const int w = conductivity.cols, h = conductivity.rows;
  GridLaplacian& a = workspace.laplacian;
  if (a.width != w || a.height != h) a.Reset(w, h);
  for (int y = 0; y < h; ++y) {
    const double* rho = conductivity.ptr<double>(y);
    const double* rho_down = y + 1 < h ? conductivity.ptr<double>(y + 1) : nullptr;
    const std::uint8_t* in = field.in_field.ptr<std::uint8_t>(y);
    const std::uint8_t* in_down = y + 1 < h ? field.in_field.ptr<std::uint8_t>(y + 1) : nullptr;
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      a.active[i] = in[x];
      a.diagonal_extra[i] = 0.0;
      a.weight_x[i] = in[x] && x + 1 < w && in[x + 1] ? FaceWeight(rho[x], rho[x + 1]) : 0.0;
      a.weight_y[i] = in[x] && in_down && in_down[x] ? FaceWeight(rho[x], rho_down[x]) : 0.0;
    }
  }
  // φ = 0 at the drain: its faces become Dirichlet couplings of its neighbours.
  const int d = drain.y * w + drain.x;
  a.active[d] = 0;
  if (drain.x + 1 < w) a.diagonal_extra[d + 1] += a.weight_x[d];
  if (drain.x > 0) a.diagonal_extra[d - 1] += a.weight_x[d - 1];
  if (drain.y + 1 < h) a.diagonal_extra[d + w] += a.weight_y[d];
  if (drain.y > 0) a.diagonal_extra[d - w] += a.weight_y[d - w];

  std::vector<double>& b = workspace.rhs;
  std::vector<double>& phi = workspace.potential;
  b.assign(static_cast<size_t>(w) * h, 0.0);
  b[source.y * w + source.x] = kUnitCurrent_A;
  phi.clear();  // a zero initial guess
  GridSolverOptions solver;
  solver.relative_tolerance = options.relative_tolerance;
  solver.max_iterations = options.max_iterations;
  const GridSolveResult solved = workspace.solver.Solve(a, b, phi, solver);
  field.iterations = solved.iterations;
  field.solver_relative_residual = solved.relative_residual;
  field.status = solved.converged ? PlanStatus::kOk : PlanStatus::kNotConverged;

  // F = w(φ_i − φ_n); the drain's faces keep their weights (φ_drain = 0).
  field.potential.create(h, w, CV_64FC1);
  field.flux_x.create(h, w, CV_64FC1);
  field.flux_y.create(h, w, CV_64FC1);
  for (int y = 0; y < h; ++y) {
    double* p = field.potential.ptr<double>(y);
    double* fx = field.flux_x.ptr<double>(y);
    double* fy = field.flux_y.ptr<double>(y);
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      p[x] = phi[i];
      fx[x] = x + 1 < w ? a.weight_x[i] * (phi[i] - phi[i + 1]) : 0.0;
      fy[x] = y + 1 < h ? a.weight_y[i] * (phi[i] - phi[i + w]) : 0.0;
    }
  }
}

void SolveLeastSquaresForm(const cv::Mat& conductivity, GridCell source, GridCell drain,
                           const Faces& faces, const DynamicFieldOptions& options,
                           DynamicFieldWorkspace& workspace, DynamicField& field) {
  const int w = conductivity.cols, h = conductivity.rows;
  // Unknowns: one flux per face in the field.
  cv::Mat id_x(h, w, CV_32SC1, cv::Scalar(-1)), id_y(h, w, CV_32SC1, cv::Scalar(-1));
  int n = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (faces.weight_x.at<double>(y, x) > 0.0) id_x.at<int>(y, x) = n++;
      if (faces.weight_y.at<double>(y, x) > 0.0) id_y.at<int>(y, x) = n++;
    }
  }
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> t;
  std::vector<double> rhs;
  int row = 0;
  const auto face_x = [&](int x, int y) { return x >= 0 && x < w ? id_x.at<int>(y, x) : -1; };
  const auto face_y = [&](int x, int y) { return y >= 0 && y < h ? id_y.at<int>(y, x) : -1; };
  // Eq. 2.7b: ∇·F − S per cell in the field.
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!field.in_field.at<std::uint8_t>(y, x)) continue;
      if (const int f = face_x(x, y); f >= 0) t.emplace_back(row, f, 1.0);
      if (const int f = face_x(x - 1, y); f >= 0) t.emplace_back(row, f, -1.0);
      if (const int f = face_y(x, y); f >= 0) t.emplace_back(row, f, 1.0);
      if (const int f = face_y(x, y - 1); f >= 0) t.emplace_back(row, f, -1.0);
      const GridCell c{x, y};
      rhs.push_back(c == source ? kUnitCurrent_A : c == drain ? -kUnitCurrent_A : 0.0);
      ++row;
    }
  }
  // Eq. 2.9: circulation of F/w around each vertex whose four cells are in the field.
  for (int y = 0; y + 1 < h; ++y) {
    for (int x = 0; x + 1 < w; ++x) {
      const int a = id_x.at<int>(y, x), b = id_y.at<int>(y, x + 1);
      const int c = id_x.at<int>(y + 1, x), d = id_y.at<int>(y, x);
      if (a < 0 || b < 0 || c < 0 || d < 0) continue;
      t.emplace_back(row, a, 1.0 / faces.weight_x.at<double>(y, x));
      t.emplace_back(row, b, 1.0 / faces.weight_y.at<double>(y, x + 1));
      t.emplace_back(row, c, -1.0 / faces.weight_x.at<double>(y + 1, x));
      t.emplace_back(row, d, -1.0 / faces.weight_y.at<double>(y, x));
      rhs.push_back(0.0);
      ++row;
    }
  }
  // Smoothness λ(J1x² + J1y² + J2x² + J2y²): differences of neighbouring parallel fluxes.
  const double s = std::sqrt(options.smoothness_lambda);
  const auto pair = [&](int f, int g) {
    if (f < 0 || g < 0) return;
    t.emplace_back(row, f, s);
    t.emplace_back(row, g, -s);
    rhs.push_back(0.0);
    ++row;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int fx = id_x.at<int>(y, x), fy = id_y.at<int>(y, x);
      if (x + 1 < w) pair(fx, id_x.at<int>(y, x + 1));
      if (y + 1 < h) pair(fx, id_x.at<int>(y + 1, x));
      if (x + 1 < w) pair(fy, id_y.at<int>(y, x + 1));
      if (y + 1 < h) pair(fy, id_y.at<int>(y + 1, x));
    }
  }
  Eigen::SparseMatrix<double> b_matrix(row, n);
  b_matrix.setFromTriplets(t.begin(), t.end());
  const Eigen::Map<const Eigen::VectorXd> r(rhs.data(), static_cast<Eigen::Index>(rhs.size()));
  // Normal equations (eq. 2.11–2.14).
  const Eigen::SparseMatrix<double> normal = b_matrix.transpose() * b_matrix;
  const Eigen::VectorXd normal_rhs = b_matrix.transpose() * r;
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                           Eigen::IncompleteCholesky<double>>
      cg;
  cg.setTolerance(options.least_squares_tolerance);
  cg.setMaxIterations(options.least_squares_max_iterations);
  cg.compute(normal);
  Eigen::VectorXd guess = Eigen::VectorXd::Zero(n);
  if (options.least_squares_warm_start) {
    DynamicField potential;
    potential.in_field = field.in_field;
    SolvePotentialForm(conductivity, source, drain, options, workspace, potential);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (const int f = id_x.at<int>(y, x); f >= 0) guess[f] = potential.flux_x.at<double>(y, x);
        if (const int f = id_y.at<int>(y, x); f >= 0) guess[f] = potential.flux_y.at<double>(y, x);
      }
    }
  }
  const Eigen::VectorXd flux = cg.solveWithGuess(normal_rhs, guess);
  field.iterations = static_cast<int>(cg.iterations());
  field.solver_relative_residual = cg.error();
  field.status = cg.info() == Eigen::Success ? PlanStatus::kOk : PlanStatus::kNotConverged;

  field.flux_x = cv::Mat::zeros(h, w, CV_64FC1);
  field.flux_y = cv::Mat::zeros(h, w, CV_64FC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (const int f = id_x.at<int>(y, x); f >= 0) field.flux_x.at<double>(y, x) = flux[f];
      if (const int f = id_y.at<int>(y, x); f >= 0) field.flux_y.at<double>(y, x) = flux[f];
    }
  }
  // φ from F = w(φ_i − φ_n), integrated breadth-first from the drain.
  field.potential = cv::Mat::zeros(h, w, CV_64FC1);
  cv::Mat seen = cv::Mat::zeros(h, w, CV_8UC1);
  std::deque<GridCell> queue{drain};
  seen.at<std::uint8_t>(drain.y, drain.x) = 1;
  while (!queue.empty()) {
    const GridCell c = queue.front();
    queue.pop_front();
    const double p = field.potential.at<double>(c.y, c.x);
    const auto visit = [&](GridCell nb, double flux_c_to_nb, double weight) {
      if (weight <= 0.0 || seen.at<std::uint8_t>(nb.y, nb.x)) return;
      seen.at<std::uint8_t>(nb.y, nb.x) = 1;
      field.potential.at<double>(nb.y, nb.x) = p - flux_c_to_nb / weight;
      queue.push_back(nb);
    };
    if (c.x + 1 < w) {
      visit({c.x + 1, c.y}, field.flux_x.at<double>(c.y, c.x), faces.weight_x.at<double>(c.y, c.x));
    }
    if (c.x > 0) {
      visit({c.x - 1, c.y}, -field.flux_x.at<double>(c.y, c.x - 1),
            faces.weight_x.at<double>(c.y, c.x - 1));
    }
    if (c.y + 1 < h) {
      visit({c.x, c.y + 1}, field.flux_y.at<double>(c.y, c.x), faces.weight_y.at<double>(c.y, c.x));
    }
    if (c.y > 0) {
      visit({c.x, c.y - 1}, -field.flux_y.at<double>(c.y - 1, c.x),
            faces.weight_y.at<double>(c.y - 1, c.x));
    }
  }
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

DynamicField SolveDynamicField(const cv::Mat& conductivity, GridCell source, GridCell drain,
                               const DynamicFieldOptions& options) {
  DynamicFieldWorkspace workspace;
  DynamicField field;
  SolveDynamicField(conductivity, source, drain, options, workspace, field);
  return field;
}

void SolveDynamicField(const cv::Mat& conductivity, GridCell source, GridCell drain,
                       const DynamicFieldOptions& options, DynamicFieldWorkspace& workspace,
                       DynamicField& field) {
  field.iterations = 0;
  field.solver_relative_residual = 0.0;
  FillRegion(conductivity, source, field.in_field);
  if (!field.in_field.at<std::uint8_t>(drain.y, drain.x)) {
    field.status = PlanStatus::kNoPath;
    for (cv::Mat* m : {&field.potential, &field.flux_x, &field.flux_y}) {
      m->create(conductivity.size(), CV_64FC1);
      m->setTo(0.0);
    }
    FillCellCurrents(field);
    return;
  }
  if (options.form == FieldForm::kPotential) {
    SolvePotentialForm(conductivity, source, drain, options, workspace, field);
  } else {
    const Faces faces = FieldFaces(conductivity, field.in_field);
    SolveLeastSquaresForm(conductivity, source, drain, faces, options, workspace, field);
  }
  FillCellCurrents(field);
}

FieldDiagnostics DiagnoseField(const DynamicField& field, const cv::Mat& conductivity,
                               GridCell source, GridCell drain) {
  FieldDiagnostics d;
  const int w = conductivity.cols, h = conductivity.rows;
  const Faces faces = FieldFaces(conductivity, field.in_field);
  const auto fx = [&](int x, int y) {
    return x >= 0 && x < w ? field.flux_x.at<double>(y, x) : 0.0;
  };
  const auto fy = [&](int x, int y) {
    return y >= 0 && y < h ? field.flux_y.at<double>(y, x) : 0.0;
  };
  double residual2 = 0.0, source2 = 0.0;
  std::vector<double> free_current, face_drop;
  double obstacle_max = 0.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double j =
          std::hypot(field.current_x.at<double>(y, x), field.current_y.at<double>(y, x));
      if (!IsConducting(conductivity, {x, y})) obstacle_max = std::max(obstacle_max, j);
      if (!field.in_field.at<std::uint8_t>(y, x)) continue;
      free_current.push_back(j);
      const double out = fx(x, y) - fx(x - 1, y) + fy(x, y) - fy(x, y - 1);
      const GridCell c{x, y};
      const double s = c == source ? kUnitCurrent_A : c == drain ? -kUnitCurrent_A : 0.0;
      residual2 += (out - s) * (out - s);
      source2 += s * s;
      if (c == source) d.source_current = out;
      if (c == drain) d.drain_current = -out;
      if (const double wx = faces.weight_x.at<double>(y, x); wx > 0.0) {
        face_drop.push_back(std::abs(field.flux_x.at<double>(y, x) / wx));
      }
      if (const double wy = faces.weight_y.at<double>(y, x); wy > 0.0) {
        face_drop.push_back(std::abs(field.flux_y.at<double>(y, x) / wy));
      }
    }
  }
  d.divergence_relative_residual = std::sqrt(residual2 / source2);
  const double drop_median = Median(face_drop);
  double max_curl = 0.0;
  for (int y = 0; y + 1 < h; ++y) {
    for (int x = 0; x + 1 < w; ++x) {
      const double a = faces.weight_x.at<double>(y, x), b = faces.weight_y.at<double>(y, x + 1);
      const double c = faces.weight_x.at<double>(y + 1, x), e = faces.weight_y.at<double>(y, x);
      if (a <= 0.0 || b <= 0.0 || c <= 0.0 || e <= 0.0) continue;
      const double curl = field.flux_x.at<double>(y, x) / a +
                          field.flux_y.at<double>(y, x + 1) / b -
                          field.flux_x.at<double>(y + 1, x) / c - field.flux_y.at<double>(y, x) / e;
      max_curl = std::max(max_curl, std::abs(curl));
    }
  }
  d.max_curl_relative = drop_median > 0.0 ? max_curl / drop_median : max_curl;
  const double free_median = Median(free_current);
  d.obstacle_to_free_current = free_median > 0.0 ? obstacle_max / free_median : obstacle_max;
  return d;
}

}  // namespace fbn::nav
