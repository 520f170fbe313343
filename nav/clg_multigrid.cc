#include "nav/clg_multigrid.h"

#include <algorithm>

namespace fbn::nav {
namespace {

/// Damping ω of the block-Jacobi smoother (D⁻¹A has its spectrum in (0, 2); ω < 1 keeps the
/// smoother convergent and the cycle positive definite).
constexpr float kSmootherDamping = 0.7f;
/// Grids whose shorter side is at most this are not coarsened further, px.
constexpr int kCoarsestSide_px = 4;
/// Damped block-Jacobi sweeps on the coarsest grid.
constexpr int kCoarsestSweeps = 8;

/// One row of t = r − A·e, the edge weights wr (to the right) and wd (below) times scale.
void ResidualRow(const float* __restrict eu, const float* __restrict ev,
                 const float* __restrict d11, const float* __restrict d12,
                 const float* __restrict d22, const float* __restrict wr,
                 const float* __restrict wd, float scale, const float* __restrict ru,
                 const float* __restrict rv, std::ptrdiff_t pw, int w, float* __restrict tu,
                 float* __restrict tv) {
  for (int k = 0; k < w; ++k) {
    const float nu =
        wr[k - 1] * eu[k - 1] + wr[k] * eu[k + 1] + wd[k - pw] * eu[k - pw] + wd[k] * eu[k + pw];
    const float nv =
        wr[k - 1] * ev[k - 1] + wr[k] * ev[k + 1] + wd[k - pw] * ev[k - pw] + wd[k] * ev[k + pw];
    tu[k] = ru[k] - (d11[k] * eu[k] + d12[k] * ev[k] - scale * nu);
    tv[k] = rv[k] - (d12[k] * eu[k] + d22[k] * ev[k] - scale * nv);
  }
}

/// ResidualRow with every edge weight 1 (the zero ghosts of e drop missing neighbours).
void UnitResidualRow(const float* __restrict eu, const float* __restrict ev,
                     const float* __restrict d11, const float* __restrict d12,
                     const float* __restrict d22, float scale, const float* __restrict ru,
                     const float* __restrict rv, std::ptrdiff_t pw, int w, float* __restrict tu,
                     float* __restrict tv) {
  for (int k = 0; k < w; ++k) {
    const float nu = eu[k - 1] + eu[k + 1] + eu[k - pw] + eu[k + pw];
    const float nv = ev[k - 1] + ev[k + 1] + ev[k - pw] + ev[k + pw];
    tu[k] = ru[k] - (d11[k] * eu[k] + d12[k] * ev[k] - scale * nu);
    tv[k] = rv[k] - (d12[k] * eu[k] + d22[k] * ev[k] - scale * nv);
  }
}

/// e += S·t over n entries (S the 2×2 smoother blocks s11, s12, s22).
void SmoothAdd(const float* __restrict s11, const float* __restrict s12,
               const float* __restrict s22, const float* __restrict tu, const float* __restrict tv,
               std::size_t n, float* __restrict eu, float* __restrict ev) {
  for (std::size_t i = 0; i < n; ++i) {
    eu[i] += s11[i] * tu[i] + s12[i] * tv[i];
    ev[i] += s12[i] * tu[i] + s22[i] * tv[i];
  }
}

/// e = S·r over n entries.
void SmoothSet(const float* __restrict s11, const float* __restrict s12,
               const float* __restrict s22, const float* __restrict ru, const float* __restrict rv,
               std::size_t n, float* __restrict eu, float* __restrict ev) {
  for (std::size_t i = 0; i < n; ++i) {
    eu[i] = s11[i] * ru[i] + s12[i] * rv[i];
    ev[i] = s12[i] * ru[i] + s22[i] * rv[i];
  }
}

/// fine[k] += coarse[k / 2] for k < w.
void ProlongRow(const float* __restrict coarse, int w, float* __restrict fine) {
  const int pairs = w / 2;
  for (int K = 0; K < pairs; ++K) {
    fine[2 * K] += coarse[K];
    fine[2 * K + 1] += coarse[K];
  }
  if (w % 2 != 0) fine[w - 1] += coarse[pairs];
}

std::size_t At(std::ptrdiff_t pw, int l, int k) {
  return static_cast<std::size_t>((l + 1) * pw + k + 1);
}

/// The pixels of a grid (the size of its passes, for ForRanges).
template <typename Grid>
std::size_t Pixels(const Grid& g) {
  return static_cast<std::size_t>(g.w) * static_cast<std::size_t>(g.h);
}

/// v holds size zeros the first time; later calls of the same size keep its contents (whose
/// ghosts are still 0: no pass writes them).
void FitZeros(std::vector<float>& v, std::size_t size) {
  if (v.size() != size) v.assign(size, 0.0f);
}

}  // namespace

void ClgMultigrid::Level::SetGrid(int width, int height) {
  w = width;
  h = height;
  pw = w + 2;
  plane = static_cast<std::size_t>(pw) * (h + 2);
}

void ClgMultigrid::Build(int w, int h, const float* d11, const float* d12, const float* d22,
                         const float* er, const float* ed, float alpha, bool unit_weights) {
  std::size_t count = 1;
  for (int cw = w, ch = h; std::min(cw, ch) > kCoarsestSide_px;
       cw = (cw + 1) / 2, ch = (ch + 1) / 2)
    ++count;
  levels_.resize(count);
  Level& fine = levels_[0];
  fine.SetGrid(w, h);
  fine.op = {d11, d12, d22, er, ed, alpha, unit_weights};
  for (std::size_t k = 1; k < count; ++k) Coarsen(levels_[k - 1], levels_[k]);
  for (Level& lv : levels_) {
    FitZeros(lv.s11, lv.plane);
    FitZeros(lv.s12, lv.plane);
    FitZeros(lv.s22, lv.plane);
    // Ghost blocks are 0 (det 0) and keep a zero smoother; A is SPD, so no other det is.
    ForRanges(lv.h, Pixels(lv), [&lv](int l_begin, int l_end) {
      for (int l = l_begin; l < l_end; ++l) {
        const std::size_t i0 = At(lv.pw, l, 0);
        const float* __restrict a = lv.op.d11 + i0;
        const float* __restrict b = lv.op.d12 + i0;
        const float* __restrict c = lv.op.d22 + i0;
        float* __restrict s11 = lv.s11.data() + i0;
        float* __restrict s12 = lv.s12.data() + i0;
        float* __restrict s22 = lv.s22.data() + i0;
        for (int k = 0; k < lv.w; ++k) {
          const float f = kSmootherDamping / (a[k] * c[k] - b[k] * b[k]);
          s11[k] = f * c[k];
          s12[k] = -f * b[k];
          s22[k] = f * a[k];
        }
      }
    });
    FitZeros(lv.t, 2 * lv.plane);
    if (&lv != &fine) {
      FitZeros(lv.r, 2 * lv.plane);
      FitZeros(lv.e, 2 * lv.plane);
    }
  }
}

void ClgMultigrid::Coarsen(const Level& f, Level& c) {
  c.SetGrid((f.w + 1) / 2, (f.h + 1) / 2);
  for (std::vector<float>* v : {&c.own_d11, &c.own_d12, &c.own_d22, &c.own_er, &c.own_ed})
    FitZeros(*v, c.plane);
  c.op = {c.own_d11.data(),
          c.own_d12.data(),
          c.own_d22.data(),
          c.own_er.data(),
          c.own_ed.data(),
          1.0f,
          false};
  const float g = f.op.weight_scale;
  // Aggregate (L, K) holds fine rows 2L, 2L + 1 and columns 2K, 2K + 1. Where the grid's side is
  // odd, the second row or column is the ghost one, whose blocks and weights are 0, and the
  // weights of the last fine column (to the right) and row (below) are 0 too: so the sums
  // below need no branches.
  ForRanges(c.h, Pixels(f), [&f, &c, g](int l_begin, int l_end) {
    for (int L = l_begin; L < l_end; ++L) {
      const std::size_t r0 = At(f.pw, 2 * L, 0), r1 = r0 + static_cast<std::size_t>(f.pw);
      const std::size_t R = At(c.pw, L, 0);
      for (int K = 0; K < c.w; ++K) {
        const std::size_t a0 = r0 + 2 * static_cast<std::size_t>(K), a1 = a0 + 1;
        const std::size_t b0 = r1 + 2 * static_cast<std::size_t>(K), b1 = b0 + 1;
        const std::size_t I = R + static_cast<std::size_t>(K);
        // Inner edges of the aggregate leave its diagonal (−2g for the ordered pairs); edges
        // between aggregates add to the coarse edge weights.
        const float inner = g * (f.op.er[a0] + f.op.er[b0] + f.op.ed[a0] + f.op.ed[a1]);
        c.own_d11[I] = f.op.d11[a0] + f.op.d11[a1] + f.op.d11[b0] + f.op.d11[b1] - 2.0f * inner;
        c.own_d22[I] = f.op.d22[a0] + f.op.d22[a1] + f.op.d22[b0] + f.op.d22[b1] - 2.0f * inner;
        c.own_d12[I] = f.op.d12[a0] + f.op.d12[a1] + f.op.d12[b0] + f.op.d12[b1];
        c.own_er[I] = g * (f.op.er[a1] + f.op.er[b1]);
        c.own_ed[I] = g * (f.op.ed[b0] + f.op.ed[b1]);
      }
    }
  });
}

void ClgMultigrid::Apply(const float* r, float* z) { Cycle(0, r, z); }

void ClgMultigrid::Cycle(std::size_t k, const float* r, float* e) {
  Level& lv = levels_[k];
  const std::size_t n = lv.plane;
  const std::size_t pixels = Pixels(lv);
  const float* ru = r;
  const float* rv = r + n;
  float* eu = e;
  float* ev = e + n;
  float* tu = lv.t.data();
  float* tv = lv.t.data() + n;
  // t = r − A·e on rows [l_begin, l_end) of the interior (the ghosts of t stay 0).
  const auto residual_rows = [&](int l_begin, int l_end) {
    for (int l = l_begin; l < l_end; ++l) {
      const std::size_t i0 = At(lv.pw, l, 0);
      if (lv.op.unit_weights) {
        UnitResidualRow(eu + i0, ev + i0, lv.op.d11 + i0, lv.op.d12 + i0, lv.op.d22 + i0,
                        lv.op.weight_scale, ru + i0, rv + i0, lv.pw, lv.w, tu + i0, tv + i0);
      } else {
        ResidualRow(eu + i0, ev + i0, lv.op.d11 + i0, lv.op.d12 + i0, lv.op.d22 + i0, lv.op.er + i0,
                    lv.op.ed + i0, lv.op.weight_scale, ru + i0, rv + i0, lv.pw, lv.w, tu + i0,
                    tv + i0);
      }
    }
  };
  const auto residual = [&]() { ForRanges(lv.h, pixels, residual_rows); };
  // e = S·r (set) or e += S·t (add) over the whole plane, ghosts included (S is 0 there), in
  // ranges of padded rows.
  const auto smooth = [&](bool set) {
    ForRanges(lv.h + 2, pixels, [&](int l_begin, int l_end) {
      const std::size_t i = static_cast<std::size_t>(l_begin) * static_cast<std::size_t>(lv.pw);
      const std::size_t len =
          static_cast<std::size_t>(l_end - l_begin) * static_cast<std::size_t>(lv.pw);
      const float* s11 = lv.s11.data() + i;
      const float* s12 = lv.s12.data() + i;
      const float* s22 = lv.s22.data() + i;
      if (set) {
        SmoothSet(s11, s12, s22, ru + i, rv + i, len, eu + i, ev + i);
      } else {
        SmoothAdd(s11, s12, s22, tu + i, tv + i, len, eu + i, ev + i);
      }
    });
  };
  smooth(true);
  if (k + 1 == levels_.size()) {
    for (int sweep = 1; sweep < kCoarsestSweeps; ++sweep) {
      residual();
      smooth(false);
    }
    return;
  }
  Level& c = levels_[k + 1];
  // The residual and its restriction Pᵀ in one pass: each coarse pixel sums its aggregate (1 to
  // 4 fine pixels) of the rows just computed.
  ForRanges(c.h, pixels, [&](int l_begin, int l_end) {
    for (int L = l_begin; L < l_end; ++L) {
      const int l0 = 2 * L, l1 = std::min(2 * L + 1, lv.h - 1);
      residual_rows(l0, l1 + 1);
      const float row_factor = l1 == l0 ? 0.0f : 1.0f;
      for (std::size_t o : {std::size_t{0}, n}) {
        const float* t0 = lv.t.data() + o + At(lv.pw, l0, 0);
        const float* t1 = lv.t.data() + o + At(lv.pw, l1, 0);
        float* rc = c.r.data() + (o == 0 ? 0 : c.plane) + At(c.pw, L, 0);
        for (int K = 0; K < c.w; ++K) {
          // t of the ghost column right of the grid is 0, so an odd width needs no branch.
          rc[K] = t0[2 * K] + t0[2 * K + 1] + row_factor * (t1[2 * K] + t1[2 * K + 1]);
        }
      }
    }
  });
  Cycle(k + 1, c.r.data(), c.e.data());
  // Prolongation P: each fine pixel adds its aggregate's correction.
  ForRanges(lv.h, pixels, [&](int l_begin, int l_end) {
    for (int l = l_begin; l < l_end; ++l) {
      for (std::size_t o : {std::size_t{0}, n}) {
        float* ef = e + o + At(lv.pw, l, 0);
        const float* ec = c.e.data() + (o == 0 ? 0 : c.plane) + At(c.pw, l / 2, 0);
        ProlongRow(ec, lv.w, ef);
      }
    }
  });
  residual();
  smooth(false);
}

}  // namespace fbn::nav
