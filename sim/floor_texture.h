#pragma once
/// @file
/// Seeded procedural surface textures: the floor's albedo map and the obstacles' surface
/// patterns. Every texture is a CV_8UC1 albedo map (grey = round(255·albedo)), band-limited so
/// that, uploaded with mipmaps and trilinear (anisotropic) filtering, it images without aliasing
/// at every range the WAT-902A sees it from. Same inputs → same bytes (the RNGs are local
/// std::mt19937_64 seeded from the spec; no library distribution is used, so the bytes do not
/// depend on the standard library either).

#include <cstdint>

#include <opencv2/core.hpp>

#include "sim/scene.h"

namespace fbn::sim {

/// Texel density of the floor texture when nothing else is asked: 2.5 mm texels, finer than a
/// 320×240 pixel's footprint on the floor at the nearest visible range (≈3 mm at 0.5 m).
inline constexpr double kDefaultFloorTexelsPerMetre = 400.0;

/// The largest floor texture edge, in texels (llvmpipe's limit is 16384; this keeps the upload
/// and its mipmaps under ~90 MB). Larger rooms get a coarser texel density.
inline constexpr int kMaxFloorTextureEdge_texels = 8192;

/// A floor albedo map covering the rectangle [x_min, x_min + size_x] × [y_min, y_min + size_y]
/// of the floor (metres, frame W). Texel (column i, row j) has its centre at
/// x = x_min + (i + ½)/texels_per_m, y = y_min + (j + ½)/texels_per_m: columns run along +x_W,
/// rows along +y_W (so row 0 is the texture's t = 0 edge once uploaded).
struct FloorTextureMap {
  cv::Mat albedo;  ///< CV_8UC1
  double x_min_m = 0.0;
  double y_min_m = 0.0;
  double texels_per_m = kDefaultFloorTexelsPerMetre;
  double size_x_m() const { return albedo.cols / texels_per_m; }
  double size_y_m() const { return albedo.rows / texels_per_m; }
};

/// The floor texture of spec over the given rectangle.
///
/// - kCarpet: multi-octave band-limited value noise (bicubic-interpolated random lattices) from
///   a lattice spacing of 8 blob scales (blob scale = tile_size_m / 10, the scene format's
///   convention) down to 2 texels, amplitude ∝ spacing^0.5; blobs and fibres at once.
/// - kTile: square tiles of tile_size_m aligned with (x_min, y_min), dark grout lines
///   kGroutWidth_m wide, a per-tile albedo offset, and fine band-limited noise on each tile.
///
/// Both span mean_intensity ± contrast/2 (noise scaled so ±2.5σ fill it, the rare excess
/// clamped; then clamped to [0, 1] as well) and are smoothed by a Gaussian of
/// kAntiAliasSigma_texels so no energy sits at the texel Nyquist frequency. texels_per_m is
/// lowered, if needed, so no edge exceeds kMaxFloorTextureEdge_texels. Throws std::invalid_argument
/// for non-positive sizes or density.
FloorTextureMap MakeFloorTexture(const FloorSpec& spec, double x_min_m, double y_min_m,
                                 double size_x_m, double size_y_m,
                                 double texels_per_m = kDefaultFloorTexelsPerMetre);

/// A periodic (tileable) surface pattern for an obstacle: one period of period_m × period_m,
/// meant to be repeated over the obstacle's surface coordinates (metres).
struct SurfacePatternMap {
  cv::Mat albedo;  ///< CV_8UC1, square, periodic in both directions
  double period_m = 0.0;
};

/// The seed an obstacle's pattern is drawn from: its pattern_seed, or when that is 0 a SplitMix64
/// mix of the scene's appearance seed (the renderer passes room.floor.seed, so the sensor-noise
/// seed never changes how the world looks) and the obstacle's id.
std::uint64_t ObstaclePatternSeed(const ObstacleSpec& obstacle, std::uint64_t scene_seed);

/// The pattern of an obstacle, albedo around obstacle.intensity:
/// - kUniform: constant intensity;
/// - kChecker: squares of pattern_scale_m alternating intensity and intensity·(1 −
///   kCheckerContrast) (period 2·pattern_scale_m, edges smoothed over a texel);
/// - kNoise: periodic band-limited noise with blobs of pattern_scale_m, spanning
///   intensity·(1 ± kObstacleNoiseContrast/2) clamped to [0, 1] (period 8·pattern_scale_m).
SurfacePatternMap MakeObstaclePattern(const ObstacleSpec& obstacle, std::uint64_t seed);

inline constexpr double kGroutWidth_m = 0.005;
inline constexpr double kAntiAliasSigma_texels = 0.7;
inline constexpr double kCheckerContrast = 0.6;
inline constexpr double kObstacleNoiseContrast = 0.5;

}  // namespace fbn::sim
