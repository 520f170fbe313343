// The multigrid preconditioner of the CLG solver on random SPD systems with weighted edges: one
// application B is symmetric and positive definite (as CG requires), its V-cycle reduces a
// smooth error in the energy norm, its ghosts are 0, and its bytes do not depend on the thread
// count.
#include "nav/clg_multigrid.h"

#include <cmath>
#include <cstddef>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tests/nav/scoped_threads.h"

namespace fbn::nav {
namespace {

/// Relative tolerance of rᵀB s = sᵀB r (float arithmetic in B, sums in double).
constexpr double kSymmetryRelTol = 1e-4;
/// The V-cycle as an iteration x ← x + B(b − Ax) must cut the energy norm of a smooth error
/// (System::Smooth) at least this much in one step on the systems below (the coarse correction's
/// work: the smoother alone removes little of it; measured 0.14 to 0.26).
constexpr double kMaxErrorContraction = 0.5;
/// α of the systems: weights the edges against the data blocks.
constexpr float kAlpha = 2.0f;

/// A w×h CLG-like system in the padded layout of ClgMultigrid::Build: data blocks J (random
/// positive semidefinite of rank 1, plus a small multiple of I) plus α times the weighted degree,
/// edge weights in [0.05, 1] (all 1 where unit), 0 on the ghosts and across the border.
struct System {
  int w = 0, h = 0;
  std::ptrdiff_t pw = 0;
  std::size_t plane = 0;
  std::vector<float> d11, d12, d22, er, ed;

  System(int width, int height, bool unit, std::uint32_t seed)
      : w(width), h(height), pw(width + 2), plane(static_cast<std::size_t>(pw) * (height + 2)) {
    for (std::vector<float>* v : {&d11, &d12, &d22, &er, &ed}) v->assign(plane, 0.0f);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> weight(0.05f, 1.0f), gradient(-1.0f, 1.0f);
    for (int l = 0; l < h; ++l) {
      for (int k = 0; k < w; ++k) {
        if (k + 1 < w) er[At(l, k)] = unit ? 1.0f : weight(rng);
        if (l + 1 < h) ed[At(l, k)] = unit ? 1.0f : weight(rng);
      }
    }
    for (int l = 0; l < h; ++l) {
      for (int k = 0; k < w; ++k) {
        const std::size_t i = At(l, k);
        const float degree = er[i] + er[i - 1] + ed[i] + ed[i - static_cast<std::size_t>(pw)];
        const float gx = gradient(rng), gy = gradient(rng);
        d11[i] = gx * gx + kAlpha * degree + 1e-3f;
        d12[i] = gx * gy;
        d22[i] = gy * gy + kAlpha * degree + 1e-3f;
      }
    }
  }
  std::size_t At(int l, int k) const { return static_cast<std::size_t>((l + 1) * pw + k + 1); }
  void Build(ClgMultigrid& mg, bool unit) const {
    mg.Build(w, h, d11.data(), d12.data(), d22.data(), er.data(), ed.data(), kAlpha, unit);
  }
  /// A random vector, 0 on the ghosts.
  std::vector<float> Random(std::uint32_t seed) const {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> value(-1.0f, 1.0f);
    std::vector<float> x(2 * plane, 0.0f);
    for (std::size_t o : {std::size_t{0}, plane})
      for (int l = 0; l < h; ++l)
        for (int k = 0; k < w; ++k) x[o + At(l, k)] = value(rng);
    return x;
  }
  /// A smooth vector: the lowest sine mode of the grid on u, the next along x on v (the error
  /// block-Jacobi smoothing alone hardly reduces).
  std::vector<double> Smooth() const {
    std::vector<double> x(2 * plane, 0.0);
    for (int l = 0; l < h; ++l) {
      for (int k = 0; k < w; ++k) {
        const double sx = M_PI * (k + 1) / (w + 1), sy = M_PI * (l + 1) / (h + 1);
        x[At(l, k)] = std::sin(sx) * std::sin(sy);
        x[plane + At(l, k)] = std::sin(2.0 * sx) * std::sin(sy);
      }
    }
    return x;
  }
  /// A·x in double.
  std::vector<double> Apply(const std::vector<double>& x) const {
    std::vector<double> y(2 * plane, 0.0);
    const std::size_t down = static_cast<std::size_t>(pw);
    for (int l = 0; l < h; ++l) {
      for (int k = 0; k < w; ++k) {
        const std::size_t i = At(l, k);
        for (std::size_t o : {std::size_t{0}, plane}) {
          const double n = er[i - 1] * x[o + i - 1] + er[i] * x[o + i + 1] +
                           ed[i - down] * x[o + i - down] + ed[i] * x[o + i + down];
          y[o + i] = -kAlpha * n;
        }
        y[i] += d11[i] * x[i] + d12[i] * x[plane + i];
        y[plane + i] += d12[i] * x[i] + d22[i] * x[plane + i];
      }
    }
    return y;
  }
};

template <typename A, typename B>
double Dot(const std::vector<A>& a, const std::vector<B>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += static_cast<double>(a[i]) * b[i];
  return s;
}

std::vector<float> ApplyB(ClgMultigrid& mg, const std::vector<float>& r) {
  std::vector<float> z(r.size(), 1.0f);
  mg.Apply(r.data(), z.data());
  return z;
}

/// Grids: odd and even sides, one large enough for the parallel passes (kParallelMinPixels).
struct Grid {
  int w, h;
};
constexpr Grid kGrids[] = {{181, 123}, {64, 48}, {37, 21}};

TEST(ClgMultigrid, IsSymmetricPositiveDefinite) {
  for (const Grid& g : kGrids) {
    for (const bool unit : {false, true}) {
      SCOPED_TRACE(::testing::Message() << g.w << "x" << g.h << (unit ? " unit" : " weighted"));
      const System sys(g.w, g.h, unit, 1);
      ClgMultigrid mg;
      sys.Build(mg, unit);
      EXPECT_GT(mg.levels(), 2);
      const std::vector<float> r = sys.Random(2), s = sys.Random(3);
      const std::vector<float> br = ApplyB(mg, r), bs = ApplyB(mg, s);
      const double rbr = Dot(r, br), sbs = Dot(s, bs);
      EXPECT_GT(rbr, 0.0);
      EXPECT_GT(sbs, 0.0);
      EXPECT_NEAR(Dot(r, bs), Dot(s, br), kSymmetryRelTol * std::sqrt(rbr * sbs));
    }
  }
}

TEST(ClgMultigrid, CycleReducesTheErrorInTheEnergyNorm) {
  for (const Grid& g : kGrids) {
    SCOPED_TRACE(::testing::Message() << g.w << "x" << g.h);
    const System sys(g.w, g.h, false, 4);
    ClgMultigrid mg;
    sys.Build(mg, false);
    // Solving A x = 0 from the error x: one step leaves x − B·A·x.
    const std::vector<double> x = sys.Smooth();
    const std::vector<double> ax = sys.Apply(x);
    const std::vector<float> axf(ax.begin(), ax.end());
    const std::vector<float> bax = ApplyB(mg, axf);
    std::vector<double> err(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) err[i] = x[i] - bax[i];
    const double before = Dot(x, ax), after = Dot(err, sys.Apply(err));
    EXPECT_LT(std::sqrt(after / before), kMaxErrorContraction);
  }
}

TEST(ClgMultigrid, GhostsAreZeroAndUnitWeightsMatchWeightsOfOne) {
  const Grid g = kGrids[0];
  const System sys(g.w, g.h, true, 6);
  ClgMultigrid weighted, unit;
  sys.Build(weighted, false);
  sys.Build(unit, true);
  const std::vector<float> r = sys.Random(7);
  const std::vector<float> zw = ApplyB(weighted, r), zu = ApplyB(unit, r);
  // Weights of 1 multiply exactly and 0 weights meet 0 ghosts: the same floats either way.
  EXPECT_EQ(std::memcmp(zw.data(), zu.data(), zw.size() * sizeof(float)), 0);
  for (std::size_t o : {std::size_t{0}, sys.plane}) {
    for (int l = -1; l <= g.h; ++l) {
      for (int k = -1; k <= g.w; ++k) {
        if (l >= 0 && l < g.h && k >= 0 && k < g.w) continue;
        ASSERT_EQ(zw[o + sys.At(l, k)], 0.0f) << "ghost " << l << ", " << k;
      }
    }
  }
}

TEST(ClgMultigrid, ThreadCountDoesNotChangeTheBytes) {
  for (const Grid& g : kGrids) {
    for (const bool unit : {false, true}) {
      SCOPED_TRACE(::testing::Message() << g.w << "x" << g.h << (unit ? " unit" : " weighted"));
      const System sys(g.w, g.h, unit, 8);
      const std::vector<float> r = sys.Random(9);
      std::vector<std::vector<float>> z;
      for (const int threads : {1, 2, 3}) {
        const ScopedThreads scoped(threads);
        ClgMultigrid mg;
        sys.Build(mg, unit);
        z.push_back(ApplyB(mg, r));
        z.push_back(ApplyB(mg, r));  // a second Apply on the same buffers
      }
      for (std::size_t j = 1; j < z.size(); ++j)
        EXPECT_EQ(std::memcmp(z[0].data(), z[j].data(), z[0].size() * sizeof(float)), 0) << j;
    }
  }
}

}  // namespace
}  // namespace fbn::nav
