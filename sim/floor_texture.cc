#include "sim/floor_texture.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace fbn::sim {
namespace {

// Carpet: octave lattice spacings run from kCarpetCoarsestBlobs blob scales down to
// kFinestLatticeSpacing_texels, amplitude ∝ spacing^kCarpetSpectralExponent.
constexpr double kCarpetBlobsPerTileSize = 0.1;  // blob scale = tile_size_m / 10 (scene format)
constexpr double kCarpetCoarsestBlobs = 8.0;
constexpr int kFinestLatticeSpacing_texels = 2;
constexpr double kCarpetSpectralExponent = 0.25;
// Noise normalisation: ±kNoiseSpanSigmas standard deviations map onto the stated peak-to-peak.
constexpr double kNoiseSpanSigmas = 2.5;
// Tile: share of the contrast taken by the per-tile offset and by the fine noise; the grout sits
// at the bottom of the range.
constexpr double kTileOffsetShare = 0.25;
constexpr double kTileNoiseShare = 0.25;
constexpr double kTileNoiseSpacing_m = 0.01;
// Obstacle patterns: texels per period.
constexpr int kCheckerPeriod_texels = 64;
constexpr int kNoisePeriod_texels = 256;
constexpr double kNoisePeriod_scales = 8.0;
constexpr int kUniformPattern_texels = 4;

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Uniform in [−1, 1) from the top 24 bits of one draw (exact in float, library-independent).
float UniformSigned(std::mt19937_64& rng) {
  return static_cast<float>(rng() >> 40) * (2.0f / 16777216.0f) - 1.0f;
}

cv::Mat RandomLattice(std::mt19937_64& rng, int rows, int cols) {
  cv::Mat lattice(rows, cols, CV_32FC1);
  for (int r = 0; r < rows; ++r) {
    float* row = lattice.ptr<float>(r);
    for (int c = 0; c < cols; ++c) row[c] = UniformSigned(rng);
  }
  return lattice;
}

/// Band-limited value noise of size rows × cols: a random lattice of spacing_texels
/// interpolated bicubically, at a random phase.
cv::Mat LatticeNoise(std::mt19937_64& rng, int rows, int cols, int spacing_texels) {
  constexpr int kPadCells = 2;  // bicubic support
  const int lattice_rows = rows / spacing_texels + 2 * kPadCells + 2;
  const int lattice_cols = cols / spacing_texels + 2 * kPadCells + 2;
  const cv::Mat lattice = RandomLattice(rng, lattice_rows, lattice_cols);
  cv::Mat upsampled;
  cv::resize(lattice, upsampled,
             cv::Size(lattice_cols * spacing_texels, lattice_rows * spacing_texels), 0, 0,
             cv::INTER_CUBIC);
  const int dx = kPadCells * spacing_texels + static_cast<int>(rng() % spacing_texels);
  const int dy = kPadCells * spacing_texels + static_cast<int>(rng() % spacing_texels);
  return upsampled(cv::Rect(dx, dy, cols, rows)).clone();
}

/// Periodic value noise: an n × n lattice on a torus interpolated bicubically to
/// (n·spacing)² texels, periodic with that size.
cv::Mat PeriodicLatticeNoise(std::mt19937_64& rng, int cells, int spacing_texels) {
  constexpr int kPadCells = 2;
  const cv::Mat lattice = RandomLattice(rng, cells, cells);
  cv::Mat padded;
  cv::copyMakeBorder(lattice, padded, kPadCells, kPadCells, kPadCells, kPadCells, cv::BORDER_WRAP);
  cv::Mat upsampled;
  cv::resize(padded, upsampled,
             cv::Size(padded.cols * spacing_texels, padded.rows * spacing_texels), 0, 0,
             cv::INTER_CUBIC);
  const int size = cells * spacing_texels;
  const int offset = kPadCells * spacing_texels;
  return upsampled(cv::Rect(offset, offset, size, size)).clone();
}

/// Gaussian smoothing of a periodic image (wrap-around borders).
cv::Mat PeriodicBlur(const cv::Mat& image, double sigma_texels) {
  const int pad = static_cast<int>(std::ceil(4.0 * sigma_texels)) + 1;
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, pad, pad, pad, pad, cv::BORDER_WRAP);
  cv::GaussianBlur(padded, padded, cv::Size(0, 0), sigma_texels);
  return padded(cv::Rect(pad, pad, image.cols, image.rows)).clone();
}

/// Zero-mean, unit-span noise: (x − mean) / (2·kNoiseSpanSigmas·std), so ±½ spans ±2.5σ.
cv::Mat NormalizeSpan(const cv::Mat& noise) {
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(noise, mean, stddev);
  cv::Mat out;
  const double sd = std::max(stddev[0], 1e-12);
  noise.convertTo(out, CV_32F, 1.0 / (2.0 * kNoiseSpanSigmas * sd),
                  -mean[0] / (2.0 * kNoiseSpanSigmas * sd));
  return out;
}

/// Albedo clamped to [lo, hi] ∩ [0, 1], as 8-bit grey.
cv::Mat ToAlbedo8(const cv::Mat& albedo, double lo = 0.0, double hi = 1.0) {
  cv::Mat clamped = cv::max(cv::min(albedo, std::min(hi, 1.0)), std::max(lo, 0.0));
  cv::Mat out;
  clamped.convertTo(out, CV_8U, 255.0);
  return out;
}

cv::Mat CarpetAlbedo(const FloorSpec& spec, int rows, int cols, double texels_per_m) {
  std::mt19937_64 rng(SplitMix64(spec.seed));
  const double blob_m = spec.tile_size_m * kCarpetBlobsPerTileSize;
  const int coarsest =
      std::max(kFinestLatticeSpacing_texels,
               static_cast<int>(std::lround(kCarpetCoarsestBlobs * blob_m * texels_per_m)));
  cv::Mat sum = cv::Mat::zeros(rows, cols, CV_32FC1);
  for (int spacing = coarsest; spacing >= kFinestLatticeSpacing_texels; spacing /= 2) {
    const double amplitude =
        std::pow(static_cast<double>(spacing) / coarsest, kCarpetSpectralExponent);
    cv::scaleAdd(LatticeNoise(rng, rows, cols, spacing), amplitude, sum, sum);
  }
  cv::GaussianBlur(sum, sum, cv::Size(0, 0), kAntiAliasSigma_texels);
  cv::Mat albedo = NormalizeSpan(sum) * spec.contrast + spec.mean_intensity;
  return ToAlbedo8(albedo, spec.mean_intensity - 0.5 * spec.contrast,
                   spec.mean_intensity + 0.5 * spec.contrast);
}

cv::Mat TileAlbedo(const FloorSpec& spec, int rows, int cols, double texels_per_m) {
  std::mt19937_64 rng(SplitMix64(spec.seed));
  const int spacing = std::max(kFinestLatticeSpacing_texels,
                               static_cast<int>(std::lround(kTileNoiseSpacing_m * texels_per_m)));
  const cv::Mat fine = NormalizeSpan(LatticeNoise(rng, rows, cols, spacing));
  const std::uint64_t tile_seed = rng();
  const double grout_half_m = 0.5 * kGroutWidth_m;
  const double grout_albedo = spec.mean_intensity - 0.5 * spec.contrast;
  cv::Mat albedo(rows, cols, CV_32FC1);
  for (int j = 0; j < rows; ++j) {
    const double y_m = (j + 0.5) / texels_per_m;
    const double ty = y_m / spec.tile_size_m;
    const auto tile_j = static_cast<std::int64_t>(std::floor(ty));
    const double dy_m = std::min(ty - tile_j, tile_j + 1 - ty) * spec.tile_size_m;
    float* row = albedo.ptr<float>(j);
    const float* fine_row = fine.ptr<float>(j);
    for (int i = 0; i < cols; ++i) {
      const double x_m = (i + 0.5) / texels_per_m;
      const double tx = x_m / spec.tile_size_m;
      const auto tile_i = static_cast<std::int64_t>(std::floor(tx));
      const double dx_m = std::min(tx - tile_i, tile_i + 1 - tx) * spec.tile_size_m;
      if (std::min(dx_m, dy_m) < grout_half_m) {
        row[i] = static_cast<float>(grout_albedo);
        continue;
      }
      const std::uint64_t h =
          SplitMix64(tile_seed ^ SplitMix64(static_cast<std::uint64_t>(tile_i) * 0x100000001B3ULL +
                                            static_cast<std::uint64_t>(tile_j)));
      const double offset = static_cast<double>(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
      row[i] = static_cast<float>(
          spec.mean_intensity +
          spec.contrast * (kTileOffsetShare * offset + 2.0 * kTileNoiseShare * fine_row[i]));
    }
  }
  cv::GaussianBlur(albedo, albedo, cv::Size(0, 0), kAntiAliasSigma_texels);
  return ToAlbedo8(albedo, grout_albedo, spec.mean_intensity + 0.5 * spec.contrast);
}

}  // namespace

FloorTextureMap MakeFloorTexture(const FloorSpec& spec, double x_min_m, double y_min_m,
                                 double size_x_m, double size_y_m, double texels_per_m) {
  if (!(size_x_m > 0.0) || !(size_y_m > 0.0) || !(texels_per_m > 0.0) ||
      !(spec.tile_size_m > 0.0)) {
    throw std::invalid_argument(
        "MakeFloorTexture: sizes, texel density and tile_size_m must be positive (got " +
        std::to_string(size_x_m) + " x " + std::to_string(size_y_m) + " m, " +
        std::to_string(texels_per_m) + " texels/m, tile " + std::to_string(spec.tile_size_m) +
        " m)");
  }
  const double longest_m = std::max(size_x_m, size_y_m);
  texels_per_m = std::min(texels_per_m, kMaxFloorTextureEdge_texels / longest_m);
  FloorTextureMap map;
  map.x_min_m = x_min_m;
  map.y_min_m = y_min_m;
  map.texels_per_m = texels_per_m;
  const int cols = std::max(1, static_cast<int>(std::ceil(size_x_m * texels_per_m)));
  const int rows = std::max(1, static_cast<int>(std::ceil(size_y_m * texels_per_m)));
  map.albedo = spec.texture == FloorTexture::kCarpet ? CarpetAlbedo(spec, rows, cols, texels_per_m)
                                                     : TileAlbedo(spec, rows, cols, texels_per_m);
  return map;
}

std::uint64_t ObstaclePatternSeed(const ObstacleSpec& obstacle, std::uint64_t scene_seed) {
  if (obstacle.pattern_seed != 0) return obstacle.pattern_seed;
  return SplitMix64(scene_seed ^ SplitMix64(static_cast<std::uint64_t>(obstacle.id)));
}

SurfacePatternMap MakeObstaclePattern(const ObstacleSpec& obstacle, std::uint64_t seed) {
  if (!(obstacle.pattern_scale_m > 0.0)) {
    throw std::invalid_argument("MakeObstaclePattern: obstacle " + std::to_string(obstacle.id) +
                                " pattern_scale_m must be positive, got " +
                                std::to_string(obstacle.pattern_scale_m));
  }
  SurfacePatternMap map;
  const double intensity = obstacle.intensity;
  switch (obstacle.pattern) {
    case SurfacePattern::kUniform: {
      map.period_m = obstacle.pattern_scale_m;
      map.albedo = ToAlbedo8(
          cv::Mat(kUniformPattern_texels, kUniformPattern_texels, CV_32FC1, cv::Scalar(intensity)));
      break;
    }
    case SurfacePattern::kChecker: {
      map.period_m = 2.0 * obstacle.pattern_scale_m;
      cv::Mat checker(kCheckerPeriod_texels, kCheckerPeriod_texels, CV_32FC1);
      const int half = kCheckerPeriod_texels / 2;
      for (int j = 0; j < checker.rows; ++j) {
        for (int i = 0; i < checker.cols; ++i) {
          const bool light = (i < half) == (j < half);
          checker.at<float>(j, i) =
              static_cast<float>(light ? intensity : intensity * (1.0 - kCheckerContrast));
        }
      }
      map.albedo = ToAlbedo8(PeriodicBlur(checker, kAntiAliasSigma_texels));
      break;
    }
    case SurfacePattern::kNoise: {
      map.period_m = kNoisePeriod_scales * obstacle.pattern_scale_m;
      std::mt19937_64 rng(SplitMix64(seed));
      const int cells = static_cast<int>(kNoisePeriod_scales);
      cv::Mat sum = cv::Mat::zeros(kNoisePeriod_texels, kNoisePeriod_texels, CV_32FC1);
      // Three octaves: blobs of one, ½ and ¼ pattern scale, amplitude ∝ spacing^0.5.
      for (int octave = 0, n = cells; octave < 3; ++octave, n *= 2) {
        cv::scaleAdd(PeriodicLatticeNoise(rng, n, kNoisePeriod_texels / n),
                     std::pow(0.5, 0.5 * octave), sum, sum);
      }
      cv::Mat albedo =
          (NormalizeSpan(PeriodicBlur(sum, kAntiAliasSigma_texels)) * kObstacleNoiseContrast +
           1.0) *
          intensity;
      map.albedo = ToAlbedo8(albedo);
      break;
    }
  }
  return map;
}

}  // namespace fbn::sim
