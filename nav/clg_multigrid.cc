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

/// One component of a row of t = r − A·e: t = r − (a·eu + b·ev − scale·n), n the sum over the
/// 4-neighbours of x (eu for the u component, ev for v) times the edge weights wr (to the
/// right) and wd (below), or times 1 where Unit.
template <bool Unit>
void ResidualComponent(const float* __restrict x, const float* __restrict eu,
                       const float* __restrict ev, const float* __restrict a,
                       const float* __restrict b, const float* __restrict wr,
                       const float* __restrict wd, float scale, const float* __restrict r,
                       std::ptrdiff_t pw, int w, float* __restrict t) {
  for (int k = 0; k < w; ++k) {
    float n;
    if constexpr (Unit) {
      n = x[k - 1] + x[k + 1] + x[k - pw] + x[k + pw];
    } else {
      n = wr[k - 1] * x[k - 1] + wr[k] * x[k + 1] + wd[k - pw] * x[k - pw] + wd[k] * x[k + pw];
    }
    t[k] = r[k] - (a[k] * eu[k] + b[k] * ev[k] - scale * n);
  }
}

/// One row of t = r − A·e (the blocks d11, d12, d22; the edge weights wr, wd times scale, or 1
/// where Unit: the zero ghosts of e then drop missing neighbours), a component at a time.
template <bool Unit>
void ResidualRow(const float* eu, const float* ev, const float* d11, const float* d12,
                 const float* d22, const float* wr, const float* wd, float scale, const float* ru,
                 const float* rv, std::ptrdiff_t pw, int w, float* tu, float* tv) {
  ResidualComponent<Unit>(eu, eu, ev, d11, d12, wr, wd, scale, ru, pw, w, tu);
  ResidualComponent<Unit>(ev, eu, ev, d12, d22, wr, wd, scale, rv, pw, w, tv);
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

/// v holds at least size entries, those beyond its former size 0.
void GrowZeros(std::vector<float>& v, std::size_t size) {
  if (v.size() < size) v.resize(size, 0.0f);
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
    lv.t.clear();  // its layout is Cycle's, which grows it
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
  const std::ptrdiff_t pw = lv.pw;
  const std::size_t row_len = static_cast<std::size_t>(pw);
  const float* ru = r;
  const float* rv = r + n;
  float* eu = e;
  float* ev = e + n;
  // The start of padded row l of a plane (l = −1 and l = h are the ghost rows).
  const auto row = [row_len](int l) { return static_cast<std::size_t>(l + 1) * row_len; };
  // t = r − A·e on interior row l into the padded rows tu, tv (their ghosts are left as they
  // are: 0).
  const auto residual_row = [&](int l, float* tu, float* tv) {
    const std::size_t i0 = At(pw, l, 0);
    if (lv.op.unit_weights) {
      ResidualRow<true>(eu + i0, ev + i0, lv.op.d11 + i0, lv.op.d12 + i0, lv.op.d22 + i0, nullptr,
                        nullptr, lv.op.weight_scale, ru + i0, rv + i0, pw, lv.w, tu + 1, tv + 1);
    } else {
      ResidualRow<false>(eu + i0, ev + i0, lv.op.d11 + i0, lv.op.d12 + i0, lv.op.d22 + i0,
                         lv.op.er + i0, lv.op.ed + i0, lv.op.weight_scale, ru + i0, rv + i0, pw,
                         lv.w, tu + 1, tv + 1);
    }
  };
  // e = S·r on padded row l, ghosts included (S is 0 there, so the ghosts of e stay 0).
  const auto smooth_set_row = [&](int l) {
    const std::size_t i = row(l);
    SmoothSet(lv.s11.data() + i, lv.s12.data() + i, lv.s22.data() + i, ru + i, rv + i, row_len,
              eu + i, ev + i);
  };
  // e += S·t on padded row l, ghosts included, t the padded rows tu, tv.
  const auto smooth_add_row = [&](int l, const float* tu, const float* tv) {
    const std::size_t i = row(l);
    SmoothAdd(lv.s11.data() + i, lv.s12.data() + i, lv.s22.data() + i, tu, tv, row_len, eu + i,
              ev + i);
  };
  if (k + 1 == levels_.size()) {
    // The coarsest grid: damped block-Jacobi sweeps, each a pass over the grid, t a whole plane
    // (0 on the ghosts).
    GrowZeros(lv.t, 2 * n);
    float* tu = lv.t.data();
    float* tv = lv.t.data() + n;
    ForRanges(lv.h + 2, pixels, [&](int l_begin, int l_end) {
      for (int l = l_begin - 1; l < l_end - 1; ++l) smooth_set_row(l);
    });
    for (int sweep = 1; sweep < kCoarsestSweeps; ++sweep) {
      ForRanges(lv.h, pixels, [&](int l_begin, int l_end) {
        for (int l = l_begin; l < l_end; ++l) residual_row(l, tu + row(l), tv + row(l));
      });
      ForRanges(lv.h + 2, pixels, [&](int l_begin, int l_end) {
        for (int l = l_begin - 1; l < l_end - 1; ++l) smooth_add_row(l, tu + row(l), tv + row(l));
      });
    }
    return;
  }
  Level& c = levels_[k + 1];
  // Both passes below split the fine rows into ranges that start at even rows (whole rows of
  // aggregates), range i being [range_begin(i), range_begin(i + 1)). Each range computes its
  // rows in order; the rows it shares with its neighbours (its first and last, which their
  // residuals read) are done before or after the parallel pass.
  const int threads = cv::getNumThreads();
  const int ranges =
      threads > 1 && pixels >= kParallelMinPixels ? std::min(c.h, threads * kRangesPerThread) : 1;
  const auto range_begin = [&](int i) {
    return std::min(lv.h, 2 * static_cast<int>(static_cast<long long>(c.h) * i / ranges));
  };
  const auto for_each_range = [&](const auto& body) {
    ForRanges(ranges, pixels, [&](int i_begin, int i_end) {
      for (int i = i_begin; i < i_end; ++i) body(i, range_begin(i), range_begin(i + 1));
    });
  };
  // t lives in slots of two padded rows (u then v): the first slot is never written (the t of
  // the ghost rows, 0), then kTSlots per range: 0 and 1 alternate, 2 and 3 keep the range's
  // first and last row for the smoothing after the parallel pass.
  constexpr std::size_t kTSlots = 4;
  GrowZeros(lv.t, (1 + static_cast<std::size_t>(ranges) * kTSlots) * 2 * row_len);
  const float* t_zero = lv.t.data();
  const auto t_slot = [&](int i, std::size_t slot) {
    return lv.t.data() + (1 + static_cast<std::size_t>(i) * kTSlots + slot) * 2 * row_len;
  };
  // Down: e = S·r (pre-smoothing), t = r − A·e and its restriction r_c = Pᵀt, row by row: e one
  // row ahead of t, each coarse pixel summing its aggregate (1 to 4 fine pixels) of t. The e
  // rows that end the ranges (and the ghost rows) are set first.
  smooth_set_row(-1);
  smooth_set_row(lv.h);
  for (int i = 0; i < ranges; ++i) {
    const int l_begin = range_begin(i), l_end = range_begin(i + 1);
    smooth_set_row(l_begin);
    if (l_end - 1 > l_begin) smooth_set_row(l_end - 1);
  }
  for_each_range([&](int i, int l_begin, int l_end) {
    int e_next = l_begin + 1;  // the next e row to set; l_end − 1 is set already
    for (int l0 = l_begin; l0 < l_end; l0 += 2) {
      const int l1 = std::min(l0 + 1, lv.h - 1);
      float* t0 = t_slot(i, 0);
      float* t1 = l1 == l0 ? t0 : t_slot(i, 1);
      for (int l = l0; l <= l1; ++l) {
        for (; e_next <= l + 1 && e_next < l_end - 1; ++e_next) smooth_set_row(e_next);
        float* t = l == l0 ? t0 : t1;
        residual_row(l, t, t + row_len);
      }
      const float row_factor = l1 == l0 ? 0.0f : 1.0f;
      for (std::size_t o : {std::size_t{0}, row_len}) {
        const float* a = t0 + o + 1;
        const float* b = t1 + o + 1;
        float* rc = c.r.data() + (o == 0 ? 0 : c.plane) + At(c.pw, l0 / 2, 0);
        for (int K = 0; K < c.w; ++K) {
          // t of the ghost column right of the grid is 0, so an odd width needs no branch.
          rc[K] = a[2 * K] + a[2 * K + 1] + row_factor * (b[2 * K] + b[2 * K + 1]);
        }
      }
    }
  });
  Cycle(k + 1, c.r.data(), c.e.data());
  // Up: the prolongation e += P·e_c (each fine pixel adds its aggregate's correction), then
  // t = r − A·e and the post-smoothing e += S·t, row by row: row l + 1 prolonged, the residual
  // of row l, row l − 1 smoothed (the residual of row l reads row l − 1 before its smoothing).
  // The rows that end the ranges are prolonged first and smoothed last, with the ghost rows
  // (whose t is 0).
  const auto prolong_row = [&](int l) {
    for (std::size_t o : {std::size_t{0}, n}) {
      float* ef = e + o + At(pw, l, 0);
      const float* ec = c.e.data() + (o == 0 ? 0 : c.plane) + At(c.pw, l / 2, 0);
      ProlongRow(ec, lv.w, ef);
    }
  };
  for (int i = 0; i < ranges; ++i) {
    const int l_begin = range_begin(i), l_end = range_begin(i + 1);
    prolong_row(l_begin);
    if (l_end - 1 > l_begin) prolong_row(l_end - 1);
  }
  for_each_range([&](int i, int l_begin, int l_end) {
    const auto slot = [&](int l) {
      return t_slot(i, l == l_begin ? 2 : l == l_end - 1 ? 3 : static_cast<std::size_t>(l & 1));
    };
    for (int l = l_begin; l < l_end; ++l) {
      if (l + 1 < l_end - 1) prolong_row(l + 1);
      float* t = slot(l);
      residual_row(l, t, t + row_len);
      if (l - 1 > l_begin) {
        const float* t_prev = slot(l - 1);
        smooth_add_row(l - 1, t_prev, t_prev + row_len);
      }
    }
  });
  smooth_add_row(-1, t_zero, t_zero + row_len);
  smooth_add_row(lv.h, t_zero, t_zero + row_len);
  for (int i = 0; i < ranges; ++i) {
    const int l_begin = range_begin(i), l_end = range_begin(i + 1);
    const float* t_first = t_slot(i, 2);
    smooth_add_row(l_begin, t_first, t_first + row_len);
    if (l_end - 1 > l_begin) {
      const float* t_last = t_slot(i, 3);
      smooth_add_row(l_end - 1, t_last, t_last + row_len);
    }
  }
}

}  // namespace fbn::nav
