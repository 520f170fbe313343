#pragma once
// OpenCV's thread count for one scope, for the tests that compare one and several threads.

#include <opencv2/core/utility.hpp>

namespace fbn::nav {

/// Sets OpenCV's thread count and restores the previous one when it goes.
class ScopedThreads {
 public:
  explicit ScopedThreads(int threads) : before_(cv::getNumThreads()) { cv::setNumThreads(threads); }
  ~ScopedThreads() { cv::setNumThreads(before_); }
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;

 private:
  int before_;
};

}  // namespace fbn::nav
