#pragma once
/// @file
/// Splitting a pass of the navigation stages over OpenCV's threads (cv::parallel_for_, its
/// thread count; cv::setNumThreads) without making its result depend on the split: each call of
/// a body writes only what belongs to its own indices, and sums are kept per index and added in
/// order afterwards by the caller.

#include <algorithm>
#include <cstddef>

#include <opencv2/core.hpp>

namespace fbn::nav {

/// The least pixels a pass must cover to run on OpenCV's threads: smaller grids run serially,
/// where a cv::parallel_for_ call would cost more than it saves (measured at 320×240:
/// docs/flow.md, "Threads").
inline constexpr std::size_t kParallelMinPixels = 10000;
/// Ranges per thread a parallel pass is split into (measured at 320×240 on two threads: 1 gave
/// 9.9 ms, 2 10.1–10.4 ms, 4 10.2 ms).
inline constexpr int kRangesPerThread = 1;

/// Calls body(begin, end) on disjoint consecutive ranges that cover [0, count): on OpenCV's
/// threads (cv::parallel_for_) when the pass covers at least kParallelMinPixels and more than one
/// thread is set, else once for the whole range on the calling thread. The caller's result must
/// not depend on the split: each call writes only what belongs to its own indices.
template <typename Body>
void ForRanges(int count, std::size_t pixels, const Body& body) {
  const int threads = cv::getNumThreads();
  if (threads <= 1 || count < 2 || pixels < kParallelMinPixels) {
    body(0, count);
    return;
  }
  const int ranges = std::min(count, threads * kRangesPerThread);
  cv::parallel_for_(
      cv::Range(0, count), [&](const cv::Range& r) { body(r.start, r.end); }, ranges);
}

/// Calls op(rows) on ranges of the rows of a rows × cols image on OpenCV's threads (ForRanges).
/// Also for OpenCV's filters applied to a range of rows (an ROI): they read the rows beyond the
/// range from the whole image and replicate only its true border, so each row comes out as the
/// filter gives it on the whole image.
template <typename Op>
void ForRowRanges(int rows, int cols, const Op& op) {
  ForRanges(rows, static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols),
            [&op](int l_begin, int l_end) { op(cv::Range(l_begin, l_end)); });
}

/// Runs the independent tasks a and b side by side on OpenCV's threads when more than one is set
/// and the work covers at least kParallelMinPixels (the passes inside them then run serially,
/// as nested cv::parallel_for_ calls do), else a then b.
template <typename A, typename B>
void SideBySide(std::size_t pixels, const A& a, const B& b) {
  if (pixels < kParallelMinPixels || cv::getNumThreads() <= 1) {
    a();
    b();
    return;
  }
  cv::parallel_for_(
      cv::Range(0, 2),
      [&](const cv::Range& tasks) {
        for (int t = tasks.start; t < tasks.end; ++t) {
          if (t == 0) {
            a();
          } else {
            b();
          }
        }
      },
      2);
}

}  // namespace fbn::nav
