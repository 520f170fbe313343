#include "sim/scene_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "sim/scene_geometry.h"
#include "sim/scene_writer.h"

namespace fbn::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegree = kPi / 180.0;

/// Values are rounded to these steps (units per metre, per degree, per unit of albedo) so the
/// files read well: millimetres for obstacles, centimetres for rooms and poses.
constexpr double kPerMillimetre = 1000.0;
constexpr double kPerCentimetre = 100.0;
constexpr double kPerTenthDegree = 10.0;
constexpr double kPerHundredth = 100.0;
constexpr double kPerThousandth = 1000.0;

/// Every generated room has walls of this thickness.
constexpr double kWallThickness_m = 0.05;
/// Partitions meant to close a way stop this short of the room's walls (inside the free floor,
/// as the loader requires; no robot passes 2 mm).
constexpr double kSealInset_m = 0.002;
/// Scattered obstacles keep this much more than the rule's clearance from start and goal, and
/// this far inside the free floor.
constexpr double kScatterMargin_m = 0.03;
/// The start's heading: towards the point kHeadingAim_m along the shortest path (the goal, when
/// there is none), give or take kHeadingSpread_deg, so the camera sees the way it must go.
constexpr double kHeadingAim_m = 1.5;
constexpr double kHeadingSpread_deg = 45.0;
/// Share of the rooms of other kinds than dim that are lit dimly.
constexpr double kDimShare = 0.1;
/// Share of lit rooms lit by a lamp (the rest by a directional light).
constexpr double kLampShare = 0.3;
/// Floor points where a dim room's grey is checked: a kDimSamples × kDimSamples lattice.
constexpr int kDimSamples = 9;
/// A view of this reach round an enclosure, metres (MaxCyclesForSearch).
constexpr double kSearchView_m = 0.5;

double Round(double value, double per_unit) { return std::round(value * per_unit) / per_unit; }
double Mm(double value) { return Round(value, kPerMillimetre); }
double Cm(double value) { return Round(value, kPerCentimetre); }

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// A seeded source of numbers mapped from std::mt19937_64's raw output (fully specified by the
/// standard), so every library gives the same scenes.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// In [0, 1), 53 random bits.
  double Unit() {
    constexpr double kTwoToMinus53 = 1.0 / 9007199254740992.0;
    return static_cast<double>(engine_() >> 11) * kTwoToMinus53;
  }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Unit(); }
  /// In [lo, hi], both included.
  int Int(int lo, int hi) {
    return lo + static_cast<int>(engine_() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool Chance(double p) { return Unit() < p; }
  /// A seed for a texture or noise source, in [1, 2³² − 1] (0 means "derived" for patterns).
  std::uint64_t Seed() { return 1 + engine_() % 0xffffffffULL; }

 private:
  std::mt19937_64 engine_;
};

/// A candidate under construction: the scene in its canonical orientation (start on the −x
/// side, goal on the +x side) until Orient() turns it.
struct Draft {
  Scene scene;
  std::string style;             ///< what this candidate is, for its description
  double search_length_m = 0.0;  ///< unreachable kinds: see MaxCyclesForSearch()
  Eigen::Vector2d enclosure_half_extent_m = Eigen::Vector2d::Zero();
  int obstacle_count = 0;  ///< for names
  std::string failure;     ///< why the layout could not be made (empty: it was)

  double X() const { return scene.room.size_x_m / 2.0 - kWallThickness_m; }
  double Y() const { return scene.room.size_y_m / 2.0 - kWallThickness_m; }
  Eigen::Vector2d start() const { return {scene.robot.start.x_m, scene.robot.start.y_m}; }
  std::string NextName(std::string_view role) {
    return std::string(role) + "_" + std::to_string(++obstacle_count);
  }
};

/// The clearance every start and goal keeps, measured from the robot's centre.
double CentreClearance_m(const Scene& scene) {
  return scene.robot.radius_m + kGeneratedClearance_m;
}

void NewRoom(Rng& rng, Draft& d, double size_x_m, double size_y_m) {
  RoomSpec& room = d.scene.room;
  room.size_x_m = Cm(size_x_m);
  room.size_y_m = Cm(size_y_m);
  room.walls = WallSpec{Cm(rng.Uniform(0.8, 1.2)), kWallThickness_m,
                        Round(rng.Uniform(0.6, 0.85), kPerHundredth)};
  FloorSpec& floor = room.floor;
  floor.texture = rng.Chance(0.3) ? FloorTexture::kTile : FloorTexture::kCarpet;
  floor.seed = rng.Seed();
  floor.tile_size_m =
      floor.texture == FloorTexture::kTile ? Cm(rng.Uniform(0.2, 0.5)) : Cm(rng.Uniform(0.2, 0.4));
  floor.mean_intensity = Round(rng.Uniform(0.4, 0.65), kPerHundredth);
  floor.contrast = Round(rng.Uniform(0.15, 0.45), kPerHundredth);
}

void SetStart(Draft& d, double x, double y) {
  d.scene.robot.start.x_m = Cm(x);
  d.scene.robot.start.y_m = Cm(y);
}
void SetGoal(Draft& d, double x, double y) { d.scene.goal_W = {Cm(x), Cm(y)}; }

/// Colour and surface of an obstacle.
ObstacleSpec Surface(Rng& rng, ObstacleSpec o) {
  o.intensity = Round(rng.Uniform(0.45, 0.9), kPerHundredth);
  const double pick = rng.Unit();
  o.pattern = pick < 0.7    ? SurfacePattern::kNoise
              : pick < 0.85 ? SurfacePattern::kChecker
                            : SurfacePattern::kUniform;
  o.pattern_scale_m = Mm(rng.Uniform(0.02, 0.06));
  o.pattern_seed = rng.Seed();
  return o;
}

/// A box of the given footprint size about `centre`, turned by yaw_deg.
ObstacleSpec Box(Rng& rng, std::string name, const Eigen::Vector2d& centre,
                 const Eigen::Vector2d& size, double height_m, double yaw_deg = 0.0) {
  ObstacleSpec o;
  o.name = std::move(name);
  o.shape = ShapeType::kBox;
  o.position_W = {Mm(centre.x()), Mm(centre.y())};
  o.size_m = {Mm(size.x()), Mm(size.y()), Mm(height_m)};
  o.yaw_rad = Round(yaw_deg, kPerTenthDegree) * kDegree;
  return Surface(rng, o);
}

/// An axis-aligned box covering [x0, x1] × [y0, y1] or slightly less: the span is rounded
/// inwards to whole millimetres and to an even number of them, so its centre is a whole
/// millimetre too and the box never reaches past the span.
ObstacleSpec SpanBox(Rng& rng, std::string name, double x0, double x1, double y0, double y1,
                     double height_m) {
  const auto inwards = [](double lo, double hi) {
    const double a = std::ceil(lo * kPerMillimetre - 1e-6);
    double b = std::floor(hi * kPerMillimetre + 1e-6);
    if (std::fmod(b - a, 2.0) != 0.0) b -= 1.0;
    return std::pair{a, b};
  };
  const auto [ax, bx] = inwards(x0, x1);
  const auto [ay, by] = inwards(y0, y1);
  ObstacleSpec o;
  o.name = std::move(name);
  o.shape = ShapeType::kBox;
  o.position_W = {(ax + bx) / 2.0 / kPerMillimetre, (ay + by) / 2.0 / kPerMillimetre};
  o.size_m = {(bx - ax) / kPerMillimetre, (by - ay) / kPerMillimetre, Mm(height_m)};
  return Surface(rng, o);
}

ObstacleSpec Cylinder(Rng& rng, std::string name, const Eigen::Vector2d& centre, double radius_m,
                      double length_m, bool lying, double yaw_deg = 0.0) {
  ObstacleSpec o;
  o.name = std::move(name);
  o.shape = ShapeType::kCylinder;
  o.position_W = {Mm(centre.x()), Mm(centre.y())};
  o.radius_m = Mm(radius_m);
  o.length_m = Mm(length_m);
  o.lying = lying;
  o.yaw_rad = Round(yaw_deg, kPerTenthDegree) * kDegree;
  return Surface(rng, o);
}

ObstacleSpec Sphere(Rng& rng, std::string name, const Eigen::Vector2d& centre, double radius_m) {
  ObstacleSpec o;
  o.name = std::move(name);
  o.shape = ShapeType::kSphere;
  o.position_W = {Mm(centre.x()), Mm(centre.y())};
  o.radius_m = Mm(radius_m);
  return Surface(rng, o);
}

/// One obstacle of clutter: a box, an upright or lying cylinder or a sphere, `scale` times the
/// usual size, at `centre`.
ObstacleSpec ClutterItem(Rng& rng, Draft& d, const Eigen::Vector2d& centre, double scale) {
  const double pick = rng.Unit();
  const double yaw_deg = rng.Uniform(-90.0, 90.0);
  if (pick < 0.4) {
    return Box(rng, d.NextName("box"), centre,
               {scale * rng.Uniform(0.15, 0.6), scale * rng.Uniform(0.15, 0.6)},
               rng.Uniform(0.2, 0.6), yaw_deg);
  }
  if (pick < 0.6) {
    return Cylinder(rng, d.NextName("post"), centre, scale * rng.Uniform(0.05, 0.2),
                    rng.Uniform(0.2, 0.6), false);
  }
  if (pick < 0.75) {
    return Cylinder(rng, d.NextName("pipe"), centre, rng.Uniform(0.03, 0.12),
                    scale * rng.Uniform(0.3, 0.8), true, yaw_deg);
  }
  return Sphere(rng, d.NextName("ball"), centre, scale * rng.Uniform(0.08, 0.3));
}

bool Overlap(const AlignedBox2& a, const AlignedBox2& b) {
  return (a.min_W.array() <= b.max_W.array()).all() && (b.min_W.array() <= a.max_W.array()).all();
}

AlignedBox2 Rect(double x0, double x1, double y0, double y1) {
  return {{std::min(x0, x1), std::min(y0, y1)}, {std::max(x0, x1), std::max(y0, y1)}};
}

/// Strews up to `count` clutter items over `region`, each inside the free floor, clear of the
/// start and the goal and of every `keepout`.
void Scatter(Rng& rng, Draft& d, int count, const AlignedBox2& region,
             const std::vector<AlignedBox2>& keepouts = {}, double scale = 1.0) {
  const AlignedBox2 interior = RoomInterior_W(d.scene.room);
  const AlignedBox2 inside{interior.min_W.array() + kScatterMargin_m,
                           interior.max_W.array() - kScatterMargin_m};
  const double clear_m = CentreClearance_m(d.scene) + kScatterMargin_m;
  constexpr int kTriesPerItem = 30;
  int placed = 0;
  for (int tries = 0; placed < count && tries < kTriesPerItem * count; ++tries) {
    const Eigen::Vector2d centre(rng.Uniform(region.min_W.x(), region.max_W.x()),
                                 rng.Uniform(region.min_W.y(), region.max_W.y()));
    const int names_before = d.obstacle_count;
    const ObstacleSpec o = ClutterItem(rng, d, centre, scale);
    const AlignedBox2 bounds = FootprintBounds_W(o);
    const bool fits = inside.Contains(bounds) &&
                      std::none_of(keepouts.begin(), keepouts.end(),
                                   [&](const AlignedBox2& k) { return Overlap(k, bounds); }) &&
                      FootprintSignedDistance_m(o, d.start()) >= clear_m &&
                      FootprintSignedDistance_m(o, d.scene.goal_W) >= clear_m;
    if (!fits) {
      d.obstacle_count = names_before;
      continue;
    }
    d.scene.obstacles.push_back(o);
    ++placed;
  }
}

// ---------------------------------------------------------------------------------------------
// The kinds. Each lays out its scene in the canonical orientation: the start towards −x, the
// goal towards +x; Orient() then turns and mirrors the whole.

void DraftClutter(Rng& rng, Draft& d, double density_per_m2_lo, double density_per_m2_hi,
                  int max_items) {
  NewRoom(rng, d, rng.Uniform(5.0, 8.5), rng.Uniform(4.0, 7.0));
  const double X = d.X(), Y = d.Y();
  SetStart(d, -X + rng.Uniform(0.5, 1.0), rng.Uniform(-0.5, 0.5) * (Y - 0.6));
  SetGoal(d, X - rng.Uniform(0.5, 1.0), rng.Uniform(-1.0, 1.0) * (Y - 0.6));
  const AlignedBox2 band = Rect(d.start().x() + 0.5, d.scene.goal_W.x() - 0.5, -Y, Y);
  const double area_m2 = (band.max_W - band.min_W).prod();
  const double density = rng.Uniform(density_per_m2_lo, density_per_m2_hi);
  const int count = std::clamp(static_cast<int>(std::lround(density * area_m2)), 1, max_items);
  Scatter(rng, d, count, band);
  char style[64];
  std::snprintf(style, sizeof style, "%zu obstacles (%.2f per m^2)", d.scene.obstacles.size(),
                density);
  d.style = style;
}

void DraftCorridor(Rng& rng, Draft& d) {
  NewRoom(rng, d, rng.Uniform(7.0, 9.5), rng.Uniform(4.0, 6.0));
  const double X = d.X(), Y = d.Y();
  const double length_m = rng.Uniform(1.5, std::min(3.5, 2.0 * X - 4.4));
  const double width_m = rng.Uniform(kMinGeneratedGap_m, 0.9);
  const double side_m = rng.Uniform(0.08, 0.15);  // thickness of the corridor's walls
  const double height_m = rng.Uniform(0.4, 1.0);
  const double x0 = -length_m / 2.0 + rng.Uniform(-0.4, 0.4), x1 = x0 + length_m;
  const double yc = rng.Uniform(-0.5, 0.5) * (Y - width_m / 2.0 - side_m - 0.3);
  const double inner_hi = yc + width_m / 2.0, inner_lo = yc - width_m / 2.0;
  d.scene.obstacles.push_back(
      SpanBox(rng, d.NextName("corridor"), x0, x1, inner_hi, inner_hi + side_m, height_m));
  d.scene.obstacles.push_back(
      SpanBox(rng, d.NextName("corridor"), x0, x1, inner_lo - side_m, inner_lo, height_m));
  // Partitions seal the corridor's mouth (and, for some, its far end) to the room's walls.
  const double partition_m = rng.Uniform(0.08, 0.15);
  const bool both_ends = rng.Chance(0.5);
  for (const double xp :
       both_ends ? std::vector<double>{x0, x1 - partition_m} : std::vector<double>{x0}) {
    d.scene.obstacles.push_back(SpanBox(rng, d.NextName("partition"), xp, xp + partition_m,
                                        inner_hi + side_m - 0.01, Y - kSealInset_m, height_m));
    d.scene.obstacles.push_back(SpanBox(rng, d.NextName("partition"), xp, xp + partition_m,
                                        -Y + kSealInset_m, inner_lo - side_m + 0.01, height_m));
  }
  // The start 1.2–2 m before the mouth: the partition is not all the camera sees.
  SetStart(d, rng.Uniform(std::max(-X + 0.6, x0 - 2.0), x0 - 1.2), rng.Uniform(-Y + 0.6, Y - 0.6));
  SetGoal(d, rng.Uniform(x1 + 0.6, std::min(X - 0.6, x1 + 1.5)), rng.Uniform(-Y + 0.6, Y - 0.6));
  // A few things in the open parts, none in front of the corridor's ends.
  // With both ends sealed the room beside the corridor is closed off: nothing goes there.
  const std::vector<AlignedBox2> mouths = {
      Rect(x0 - 1.0, x0, inner_lo - 0.5, inner_hi + 0.5),
      Rect(x1, x1 + 1.0, inner_lo - 0.5, inner_hi + 0.5),
      both_ends ? Rect(x0, x1, -Y, Y) : Rect(x0, x1, inner_lo - 0.3, inner_hi + 0.3)};
  Scatter(rng, d, rng.Int(0, 3), Rect(-X, X, -Y, Y), mouths);
  char style[96];
  std::snprintf(style, sizeof style, "a %.2f m wide, %.1f m long corridor%s", width_m, length_m,
                both_ends ? ", sealed at both ends" : "");
  d.style = style;
}

void DraftOffice(Rng& rng, Draft& d) {
  NewRoom(rng, d, rng.Uniform(6.0, 9.0), rng.Uniform(4.0, 7.0));
  const double X = d.X(), Y = d.Y();
  const double xp = rng.Uniform(-0.8, 0.8);
  const double thickness_m = rng.Uniform(0.1, 0.15);
  const double height_m = rng.Uniform(0.9, 1.2);
  SetStart(d, rng.Uniform(-X + 0.6, xp - 1.0), rng.Uniform(-Y + 0.6, Y - 0.6));
  SetGoal(d, rng.Uniform(xp + 1.0, X - 0.6), rng.Uniform(-Y + 0.6, Y - 0.6));
  // Where the straight line from start to goal crosses the partition.
  const Eigen::Vector2d s = d.start(), g = d.scene.goal_W;
  const double y_line = s.y() + (g.y() - s.y()) * (xp - s.x()) / (g.x() - s.x());
  const double door_m = rng.Uniform(0.6, 1.1);
  // The door's near edge at least 0.3 m from the line: the straight way meets the wall.
  const double off_m = 0.3 + door_m / 2.0;
  const double lo = -Y + door_m / 2.0 + 0.1, hi = Y - door_m / 2.0 - 0.1;
  std::vector<std::pair<double, double>> choices;  // allowed door-centre intervals
  if (y_line - off_m > lo) choices.emplace_back(lo, std::min(hi, y_line - off_m));
  if (y_line + off_m < hi) choices.emplace_back(std::max(lo, y_line + off_m), hi);
  if (choices.empty()) {
    d.failure = "no room for a door off the line";
    return;
  }
  const auto& [c0, c1] =
      choices[static_cast<std::size_t>(rng.Int(0, static_cast<int>(choices.size()) - 1))];
  const double yd = rng.Uniform(c0, c1);
  d.scene.obstacles.push_back(SpanBox(rng, d.NextName("partition"), xp - thickness_m / 2.0,
                                      xp + thickness_m / 2.0, -Y + kSealInset_m, yd - door_m / 2.0,
                                      height_m));
  d.scene.obstacles.push_back(SpanBox(rng, d.NextName("partition"), xp - thickness_m / 2.0,
                                      xp + thickness_m / 2.0, yd + door_m / 2.0, Y - kSealInset_m,
                                      height_m));
  // Furniture: desks and bins, none in the doorway.
  const std::vector<AlignedBox2> doorway = {
      Rect(xp - 0.9, xp + 0.9, yd - door_m / 2.0 - 0.4, yd + door_m / 2.0 + 0.4)};
  const int desks = rng.Int(0, 4);
  const AlignedBox2 interior = RoomInterior_W(d.scene.room);
  for (int i = 0; i < desks; ++i) {
    for (int tries = 0; tries < 20; ++tries) {
      const Eigen::Vector2d c(rng.Uniform(-X, X), rng.Uniform(-Y, Y));
      const int names_before = d.obstacle_count;
      const ObstacleSpec desk =
          rng.Chance(0.6)
              ? Box(rng, d.NextName("desk"), c, {rng.Uniform(0.6, 1.2), rng.Uniform(0.5, 0.8)},
                    rng.Uniform(0.7, 0.76), rng.Chance(0.5) ? 0.0 : 90.0)
              : Cylinder(rng, d.NextName("bin"), c, rng.Uniform(0.12, 0.22), rng.Uniform(0.3, 0.6),
                         false);
      const AlignedBox2 b = FootprintBounds_W(desk);
      const double clear_m = CentreClearance_m(d.scene) + kScatterMargin_m;
      const bool fits = AlignedBox2{interior.min_W.array() + kScatterMargin_m,
                                    interior.max_W.array() - kScatterMargin_m}
                            .Contains(b) &&
                        !Overlap(b, doorway[0]) &&
                        !Overlap(b, Rect(xp - thickness_m, xp + thickness_m, -Y, Y)) &&
                        FootprintSignedDistance_m(desk, s) >= clear_m &&
                        FootprintSignedDistance_m(desk, g) >= clear_m;
      if (fits) {
        d.scene.obstacles.push_back(desk);
        break;
      }
      d.obstacle_count = names_before;
    }
  }
  char style[96];
  std::snprintf(style, sizeof style, "a partition wall with a %.2f m door %.2f m off the line",
                door_m, std::abs(yd - y_line));
  d.style = style;
}

void DraftMaze(Rng& rng, Draft& d) {
  const double cell_m = Round(rng.Uniform(1.0, 1.4), 20.0);  // 5 cm steps
  const int nx = rng.Int(4, 7), ny = rng.Int(3, 5);
  NewRoom(rng, d, nx * cell_m + 2 * kWallThickness_m, ny * cell_m + 2 * kWallThickness_m);
  const double X = d.X(), Y = d.Y();
  const double wall_m = rng.Uniform(0.08, 0.12);
  const double height_m = rng.Uniform(0.5, 1.0);
  // Walls between cells: east[i][j] between (i, j) and (i+1, j); north[i][j] between (i, j)
  // and (i, j+1). A perfect maze by a randomised depth-first search from a random cell.
  std::vector<std::vector<bool>> east(nx, std::vector<bool>(ny, true));
  std::vector<std::vector<bool>> north(nx, std::vector<bool>(ny, true));
  std::vector<std::vector<bool>> seen(nx, std::vector<bool>(ny, false));
  std::vector<std::pair<int, int>> stack = {{rng.Int(0, nx - 1), rng.Int(0, ny - 1)}};
  seen[stack[0].first][stack[0].second] = true;
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    std::vector<std::pair<int, int>> next;
    constexpr std::array<std::pair<int, int>, 4> kSteps = {{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
    for (const auto& [di, dj] : kSteps) {
      const int a = i + di, b = j + dj;
      if (a >= 0 && b >= 0 && a < nx && b < ny && !seen[a][b]) next.emplace_back(a, b);
    }
    if (next.empty()) {
      stack.pop_back();
      continue;
    }
    const auto [a, b] =
        next[static_cast<std::size_t>(rng.Int(0, static_cast<int>(next.size()) - 1))];
    if (a != i) east[std::min(a, i)][j] = false;
    if (b != j) north[i][std::min(b, j)] = false;
    seen[a][b] = true;
    stack.emplace_back(a, b);
  }
  // Some loops: each remaining wall goes with this probability.
  const double braid = rng.Uniform(0.0, 0.15);
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      if (rng.Chance(braid)) east[i][j] = false;
      if (rng.Chance(braid)) north[i][j] = false;
    }
  }
  // Runs of wall along each grid line become one box each, reaching over the joints.
  const double half = wall_m / 2.0;
  for (int i = 0; i + 1 < nx; ++i) {  // vertical lines x = −X + (i+1)·cell
    const double x = -X + (i + 1) * cell_m;
    for (int j = 0; j < ny;) {
      if (!east[i][j]) {
        ++j;
        continue;
      }
      int k = j;
      while (k < ny && east[i][k]) ++k;
      d.scene.obstacles.push_back(SpanBox(rng, d.NextName("maze"), x - half, x + half,
                                          std::max(-Y + kSealInset_m, -Y + j * cell_m - half),
                                          std::min(Y - kSealInset_m, -Y + k * cell_m + half),
                                          height_m));
      j = k;
    }
  }
  for (int j = 0; j + 1 < ny; ++j) {  // horizontal lines y = −Y + (j+1)·cell
    const double y = -Y + (j + 1) * cell_m;
    for (int i = 0; i < nx;) {
      if (!north[i][j]) {
        ++i;
        continue;
      }
      int k = i;
      while (k < nx && north[k][j]) ++k;
      d.scene.obstacles.push_back(SpanBox(
          rng, d.NextName("maze"), std::max(-X + kSealInset_m, -X + i * cell_m - half),
          std::min(X - kSealInset_m, -X + k * cell_m + half), y - half, y + half, height_m));
      i = k;
    }
  }
  // Start in a cell of the left half, goal in a cell 2–8 m away, as far right as it goes.
  const auto centre = [&](int i, int j) {
    return Eigen::Vector2d(-X + (i + 0.5) * cell_m, -Y + (j + 0.5) * cell_m);
  };
  const int si = rng.Int(0, (nx - 1) / 2), sj = rng.Int(0, ny - 1);
  std::vector<std::pair<int, int>> goals;
  for (int i = nx / 2; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const double dist = (centre(i, j) - centre(si, sj)).norm();
      if (dist >= kMinGoalDistance_m && dist <= kMaxGoalDistance_m) goals.emplace_back(i, j);
    }
  }
  if (goals.empty()) {
    d.failure = "no goal cell 2-8 m from the start";
    return;
  }
  const auto [gi, gj] =
      goals[static_cast<std::size_t>(rng.Int(0, static_cast<int>(goals.size()) - 1))];
  SetStart(d, centre(si, sj).x(), centre(si, sj).y());
  SetGoal(d, centre(gi, gj).x(), centre(gi, gj).y());
  char style[96];
  std::snprintf(style, sizeof style, "a %d x %d maze of %.2f m cells (%.2f m passages)", nx, ny,
                cell_m, cell_m - wall_m);
  d.style = style;
}

void DraftDetour(Rng& rng, Draft& d) {
  NewRoom(rng, d, rng.Uniform(6.0, 9.0), rng.Uniform(4.5, 7.0));
  const double X = d.X(), Y = d.Y();
  const int shape = rng.Int(0, 2);  // 0 straight, 1 L, 2 U
  const double arm_m = shape == 0 ? 0.0 : rng.Uniform(0.6, 1.4);
  const double xm = rng.Uniform(-0.6, 0.6);
  const double thickness_m = rng.Uniform(0.1, 0.2);
  const double height_m = rng.Uniform(0.4, 1.0);
  const double y_line = rng.Uniform(-0.3, 0.3) * Y;
  SetStart(d, rng.Uniform(-X + 0.6, xm - arm_m - 1.2), y_line + rng.Uniform(-0.4, 0.4));
  SetGoal(d, rng.Uniform(xm + 0.9, X - 0.6), y_line + rng.Uniform(-0.4, 0.4));
  const double length_m = rng.Uniform(1.5, std::min(3.8, 2.0 * Y - 1.2));
  const double yc = y_line + rng.Uniform(-0.25, 0.25) * length_m;
  const double y0 = std::max(-Y + 0.6, yc - length_m / 2.0);
  const double y1 = std::min(Y - 0.6, yc + length_m / 2.0);
  d.scene.obstacles.push_back(
      SpanBox(rng, d.NextName("wall"), xm, xm + thickness_m, y0, y1, height_m));
  // The arms point back at the robot: an L has one, a U (the potential field's trap) two.
  const bool upper_arm = shape == 2 || rng.Chance(0.5);
  const bool lower_arm = shape == 2 || (shape == 1 && !upper_arm);
  if (shape > 0 && upper_arm) {
    d.scene.obstacles.push_back(
        SpanBox(rng, d.NextName("wall"), xm - arm_m, xm, y1 - thickness_m, y1, height_m));
  }
  if (shape > 0 && lower_arm) {
    d.scene.obstacles.push_back(
        SpanBox(rng, d.NextName("wall"), xm - arm_m, xm, y0, y0 + thickness_m, height_m));
  }
  Scatter(rng, d, rng.Int(0, 3), Rect(-X, X, -Y, Y),
          {Rect(xm - arm_m - 0.6, xm + thickness_m + 0.6, y0 - 0.6, y1 + 0.6)});
  static constexpr const char* kShapes[] = {"straight", "L-shaped", "U-shaped"};
  char style[96];
  std::snprintf(style, sizeof style, "a %.1f m %s wall across the line", y1 - y0, kShapes[shape]);
  d.style = style;
}

/// Turns the obstacles of `first` onwards by yaw about `centre`.
void TurnAbout(Draft& d, std::size_t first, const Eigen::Vector2d& centre, double yaw_deg) {
  const double c = std::cos(yaw_deg * kDegree), s = std::sin(yaw_deg * kDegree);
  for (std::size_t i = first; i < d.scene.obstacles.size(); ++i) {
    ObstacleSpec& o = d.scene.obstacles[i];
    const Eigen::Vector2d r = o.position_W - centre;
    o.position_W = {Mm(centre.x() + c * r.x() - s * r.y()), Mm(centre.y() + s * r.x() + c * r.y())};
    o.yaw_rad = Round(o.yaw_rad / kDegree + yaw_deg, kPerTenthDegree) * kDegree;
  }
}

void DraftEnclosure(Rng& rng, Draft& d) {
  NewRoom(rng, d, rng.Uniform(6.0, 9.0), rng.Uniform(4.5, 7.0));
  const double X = d.X(), Y = d.Y();
  const int style = rng.Int(0, 3);  // 0 sealed pen, 1 pen with a slit, 2 ring, 3 sealed room
  const double height_m = rng.Uniform(0.3, 0.8);
  const double thickness_m = rng.Uniform(0.08, 0.15);
  char text[128];
  if (style == 3) {
    // A partition across the whole room with a slit far narrower than the robot.
    const double xp = rng.Uniform(-0.5, 1.0);
    const double slit_m = rng.Chance(0.5) ? 0.0 : rng.Uniform(0.08, 0.2);
    const double ys = rng.Uniform(-Y + 0.5, Y - 0.5);
    const double t = thickness_m;
    if (slit_m == 0.0) {
      d.scene.obstacles.push_back(SpanBox(rng, d.NextName("partition"), xp, xp + t,
                                          -Y + kSealInset_m, Y - kSealInset_m, height_m + 0.3));
    } else {
      d.scene.obstacles.push_back(SpanBox(rng, d.NextName("partition"), xp, xp + t,
                                          -Y + kSealInset_m, ys - slit_m / 2.0, height_m + 0.3));
      d.scene.obstacles.push_back(SpanBox(rng, d.NextName("partition"), xp, xp + t,
                                          ys + slit_m / 2.0, Y - kSealInset_m, height_m + 0.3));
    }
    SetStart(d, rng.Uniform(-X + 0.6, xp - 1.0), rng.Uniform(-Y + 0.6, Y - 0.6));
    SetGoal(d, rng.Uniform(xp + t + 0.6, X - 0.6), rng.Uniform(-Y + 0.6, Y - 0.6));
    d.search_length_m = (d.scene.goal_W - d.start()).norm() + 2.0 * 2.0 * Y;
    std::snprintf(text, sizeof text, "a partition sealing off the goal's end of the room%s",
                  slit_m > 0.0 ? " (a slit narrower than the robot)" : "");
    d.style = text;
    Scatter(rng, d, rng.Int(0, 3), Rect(-X, xp - 0.5, -Y, Y));
    return;
  }
  // A pen (or ring) about the goal: goal at its centre, the goal's clearance inside it.
  const double inner_m = CentreClearance_m(d.scene) + rng.Uniform(0.05, 0.4);  // half inner side
  const double outer_m = inner_m + thickness_m;
  const double reach_m = std::sqrt(2.0) * outer_m + 0.05;  // the pen's reach at any turn
  const double gx = rng.Uniform(std::max(-X + reach_m, 0.0), X - reach_m);
  const double gy = rng.Uniform(-Y + reach_m, Y - reach_m);
  SetGoal(d, gx, gy);
  const Eigen::Vector2d g = d.scene.goal_W;
  const std::size_t first = d.scene.obstacles.size();
  if (style == 2) {
    // A ring of boxes, tangential, the gaps between them far narrower than the robot.
    const int n = rng.Int(8, 12);
    const double radius_m = inner_m + thickness_m / 2.0;
    const double chord_m = 2.0 * radius_m * std::sin(kPi / n);
    const double gap_m = rng.Uniform(0.0, 0.1);
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * kPi * k / n;
      d.scene.obstacles.push_back(Box(rng, d.NextName("ring"),
                                      g + radius_m * Eigen::Vector2d(std::cos(a), std::sin(a)),
                                      {thickness_m, chord_m - gap_m}, height_m, a / kDegree));
    }
    std::snprintf(text, sizeof text, "a ring of %d boxes round the goal (gaps under %.2f m)", n,
                  gap_m + 0.03);
  } else {
    // Four walls, the x walls overlapping the corners; style 1 splits one wall by a slit.
    const double side_m = 2.0 * outer_m;
    d.scene.obstacles.push_back(Box(rng, d.NextName("pen"),
                                    g + Eigen::Vector2d(0, inner_m + thickness_m / 2.0),
                                    {side_m, thickness_m}, height_m));
    d.scene.obstacles.push_back(Box(rng, d.NextName("pen"),
                                    g - Eigen::Vector2d(0, inner_m + thickness_m / 2.0),
                                    {side_m, thickness_m}, height_m));
    d.scene.obstacles.push_back(Box(rng, d.NextName("pen"),
                                    g + Eigen::Vector2d(inner_m + thickness_m / 2.0, 0),
                                    {thickness_m, side_m - thickness_m}, height_m));
    const double slit_m = style == 1 ? rng.Uniform(0.08, 0.2) : 0.0;
    const double wx = g.x() - inner_m - thickness_m / 2.0;
    if (slit_m == 0.0) {
      d.scene.obstacles.push_back(
          Box(rng, d.NextName("pen"), {wx, g.y()}, {thickness_m, side_m - thickness_m}, height_m));
    } else {
      // The slit in the wall facing the robot, somewhere along it.
      const double span_m = side_m - thickness_m;
      const double ys = rng.Uniform(-span_m / 2.0 + 0.1, span_m / 2.0 - 0.1 - slit_m);
      const double lo_len = ys + span_m / 2.0, hi_len = span_m / 2.0 - ys - slit_m;
      d.scene.obstacles.push_back(Box(rng, d.NextName("pen"),
                                      {wx, g.y() - span_m / 2.0 + lo_len / 2.0},
                                      {thickness_m, lo_len}, height_m));
      d.scene.obstacles.push_back(Box(rng, d.NextName("pen"),
                                      {wx, g.y() + span_m / 2.0 - hi_len / 2.0},
                                      {thickness_m, hi_len}, height_m));
    }
    std::snprintf(text, sizeof text, "a %.2f m square pen round the goal%s", side_m,
                  slit_m > 0.0 ? " with a slit narrower than the robot" : "");
  }
  TurnAbout(d, first, g, Round(rng.Uniform(0.0, 90.0), kPerTenthDegree));
  d.style = text;
  // The start: 2–8 m from the goal, on the −x side of it where it can.
  for (int tries = 0; tries < 50; ++tries) {
    const Eigen::Vector2d s(rng.Uniform(-X + 0.6, X - 0.6), rng.Uniform(-Y + 0.6, Y - 0.6));
    const double dist = (s - g).norm();
    if (dist >= kMinGoalDistance_m + 0.3 && dist <= kMaxGoalDistance_m && s.x() < g.x()) {
      SetStart(d, s.x(), s.y());
      break;
    }
  }
  const double box_side_m = 2.0 * (reach_m + d.scene.robot.radius_m + kSearchView_m);
  d.search_length_m = (d.scene.goal_W - d.start()).norm() + 4.0 * box_side_m;
  Scatter(rng, d, rng.Int(0, 4), Rect(-X, X, -Y, Y),
          {Rect(g.x() - reach_m - 0.5, g.x() + reach_m + 0.5, g.y() - reach_m - 0.5,
                g.y() + reach_m + 0.5)});
}

void DraftSlalom(Rng& rng, Draft& d) {
  NewRoom(rng, d, rng.Uniform(6.5, 9.0), rng.Uniform(3.0, 5.0));
  const double X = d.X(), Y = d.Y();
  SetStart(d, -X + rng.Uniform(0.5, 0.8), rng.Uniform(-Y + 0.6, Y - 0.6));
  SetGoal(d, X - rng.Uniform(0.5, 0.8), rng.Uniform(-Y + 0.6, Y - 0.6));
  const double x0 = d.start().x() + 1.2, x1 = d.scene.goal_W.x() - 1.0;
  int n = rng.Int(2, 4);
  while (n > 1 && (x1 - x0) / (n - 1) < 1.1) --n;
  const double height_m = rng.Uniform(0.4, 1.0);
  const bool posts = rng.Chance(0.35);
  bool from_top = rng.Chance(0.5);
  for (int k = 0; k < n; ++k, from_top = !from_top) {
    const double x = n == 1 ? (x0 + x1) / 2.0 : x0 + (x1 - x0) * k / (n - 1);
    const double gap_m = rng.Uniform(0.6, 1.0);
    const double y0 = from_top ? -Y + gap_m : -Y + kSealInset_m;
    const double y1 = from_top ? Y - kSealInset_m : Y - gap_m;
    if (!posts) {
      const double t = rng.Uniform(0.08, 0.15);
      d.scene.obstacles.push_back(
          SpanBox(rng, d.NextName("barrier"), x - t / 2.0, x + t / 2.0, y0, y1, height_m));
      continue;
    }
    // A fence of posts, 3–12 cm apart: closed for the robot, open to the eye.
    const double r = rng.Uniform(0.05, 0.09);
    const double pitch = 2.0 * r + rng.Uniform(0.03, 0.12);
    const int count = std::max(1, static_cast<int>(std::floor((y1 - y0 - 2.0 * r) / pitch)) + 1);
    for (int i = 0; i < count; ++i) {
      const double y = from_top ? y1 - r - 0.003 - i * pitch : y0 + r + 0.003 + i * pitch;
      d.scene.obstacles.push_back(Cylinder(rng, d.NextName("post"), {x, y}, r, height_m, false));
    }
  }
  char style[96];
  std::snprintf(style, sizeof style, "%d staggered %s", n, posts ? "fences of posts" : "barriers");
  d.style = style;
}

void DraftAisles(Rng& rng, Draft& d) {
  NewRoom(rng, d, rng.Uniform(6.0, 9.5), rng.Uniform(4.5, 8.0));
  const double X = d.X(), Y = d.Y();
  const double depth_m = rng.Uniform(0.4, 0.7);
  const double aisle_m = rng.Uniform(0.9, 1.3);
  const double height_m = rng.Uniform(0.8, 1.6);
  const double front_m = rng.Uniform(1.4, 2.0), back_m = rng.Uniform(0.8, 1.4);
  const double xa = -X + front_m, xb = X - back_m;
  const int shelves = static_cast<int>(std::floor((2.0 * Y - aisle_m) / (depth_m + aisle_m)));
  if (shelves < 1 || xb - xa < 2.0) {
    d.failure = "no room for shelves";
    return;
  }
  // Aisles between the shelves; what is left over widens the two outer ones.
  const double outer_m = (2.0 * Y - shelves * depth_m - (shelves - 1) * aisle_m) / 2.0;
  const bool cross = rng.Chance(0.5) && xb - xa > 4.0;
  const double cross_m = rng.Uniform(0.8, 1.2);
  const double xc = (xa + xb) / 2.0 + rng.Uniform(-0.5, 0.5);
  std::vector<double> aisle_y;  // centres of the aisles between shelves and beside them
  aisle_y.push_back(-Y + outer_m / 2.0);
  for (int k = 0; k < shelves; ++k) {
    const double y0 = -Y + outer_m + k * (depth_m + aisle_m);
    if (cross) {
      d.scene.obstacles.push_back(
          SpanBox(rng, d.NextName("shelf"), xa, xc - cross_m / 2.0, y0, y0 + depth_m, height_m));
      d.scene.obstacles.push_back(
          SpanBox(rng, d.NextName("shelf"), xc + cross_m / 2.0, xb, y0, y0 + depth_m, height_m));
    } else {
      d.scene.obstacles.push_back(
          SpanBox(rng, d.NextName("shelf"), xa, xb, y0, y0 + depth_m, height_m));
    }
    aisle_y.push_back(k + 1 < shelves ? y0 + depth_m + aisle_m / 2.0 : Y - outer_m / 2.0);
  }
  // Start in the front cross-aisle facing the shelves, goal deep in an aisle.
  SetStart(d, xa - front_m / 2.0, rng.Uniform(-Y + 0.6, Y - 0.6));
  const std::size_t aisle =
      static_cast<std::size_t>(rng.Int(0, static_cast<int>(aisle_y.size()) - 1));
  SetGoal(d, rng.Uniform((xa + xb) / 2.0, xb - 0.3), aisle_y[aisle]);
  // A pallet or two in the back cross-aisle.
  Scatter(rng, d, rng.Int(0, 2), Rect(xb + 0.1, X, -Y, Y), {}, 0.8);
  char style[128];
  std::snprintf(style, sizeof style, "%d shelves, %.2f m aisles%s", shelves, aisle_m,
                cross ? " and a cross-aisle" : "");
  d.style = style;
}

void DraftKind(SceneKind kind, Rng& rng, Draft& d) {
  switch (kind) {
    case SceneKind::kClutter:
      DraftClutter(rng, d, 0.3, 1.0, 40);
      return;
    case SceneKind::kCorridor:
      DraftCorridor(rng, d);
      return;
    case SceneKind::kOffice:
      DraftOffice(rng, d);
      return;
    case SceneKind::kMaze:
      DraftMaze(rng, d);
      return;
    case SceneKind::kDetour:
      DraftDetour(rng, d);
      return;
    case SceneKind::kEnclosure:
      DraftEnclosure(rng, d);
      return;
    case SceneKind::kSlalom:
      DraftSlalom(rng, d);
      return;
    case SceneKind::kAisles:
      DraftAisles(rng, d);
      return;
    case SceneKind::kDim:
      DraftClutter(rng, d, 0.05, 0.3, 6);
      return;
  }
}

// ---------------------------------------------------------------------------------------------
// Common to every kind: orientation, heading, light, noise, expectations.

/// Turns the canonical layout by quarter·90° about the room's centre, then mirrors it (y → −y)
/// when `mirror`.
void Orient(Draft& d, int quarter, bool mirror) {
  const auto map = [&](Eigen::Vector2d p) {
    for (int q = 0; q < quarter; ++q) p = Eigen::Vector2d(-p.y(), p.x());
    if (mirror) p.y() = -p.y();
    return p;
  };
  for (ObstacleSpec& o : d.scene.obstacles) {
    o.position_W = map(o.position_W);
    double yaw = o.yaw_rad + quarter * kPi / 2.0;
    if (mirror) yaw = -yaw;
    o.yaw_rad = Round(yaw / kDegree, kPerTenthDegree) * kDegree;
  }
  const Eigen::Vector2d s = map(d.start());
  SetStart(d, s.x(), s.y());
  d.scene.goal_W = map(d.scene.goal_W);
  if (quarter % 2 == 1) std::swap(d.scene.room.size_x_m, d.scene.room.size_y_m);
}

/// Grey (8-bit) of the floor at p under the scene's lights, at the floor's mean albedo.
double FloorGrey(const Scene& scene, const Eigen::Vector2d& p) {
  constexpr double kFullScale = 255.0;
  double irradiance = 0.0;
  for (const LightSpec& light : scene.lights) {
    switch (light.type) {
      case LightType::kAmbient:
        irradiance += light.intensity;
        break;
      case LightType::kDirectional:
        irradiance += light.intensity * std::max(0.0, -light.direction_W.normalized().z());
        break;
      case LightType::kPoint: {
        const Eigen::Vector3d to_light = light.position_W - Eigen::Vector3d(p.x(), p.y(), 0.0);
        const double r = to_light.norm();
        irradiance += light.intensity * std::max(0.0, to_light.z() / r) / (r * r);
        break;
      }
    }
  }
  return std::min(kFullScale, kFullScale * scene.room.floor.mean_intensity * irradiance);
}

/// Lights the room; returns "lit by ..." for the description.
std::string Light(Rng& rng, Draft& d, bool dim) {
  Scene& scene = d.scene;
  scene.lights.clear();
  const auto lamp = [&](const Eigen::Vector2d& over, double z_lo, double z_hi, double lo,
                        double hi) {
    LightSpec light;
    light.type = LightType::kPoint;
    light.position_W = {Cm(over.x()), Cm(over.y()), Cm(rng.Uniform(z_lo, z_hi))};
    light.intensity = Round(rng.Uniform(lo, hi), kPerHundredth);
    return light;
  };
  LightSpec ambient;
  ambient.type = LightType::kAmbient;
  if (dim) {
    FloorSpec& floor = scene.room.floor;
    floor.mean_intensity = Round(rng.Uniform(0.25, 0.45), kPerHundredth);
    floor.contrast = Round(rng.Uniform(0.15, 0.35), kPerHundredth);
    ambient.intensity = Round(rng.Uniform(0.04, 0.08), kPerHundredth);
    scene.lights = {ambient, lamp({rng.Uniform(-d.X(), d.X()), rng.Uniform(-d.Y(), d.Y())}, 2.2,
                                  2.8, 0.4, 0.8)};
    return "dimly lit by one lamp";
  }
  if (rng.Chance(kLampShare)) {
    scene.room.floor.mean_intensity = Round(rng.Uniform(0.5, 0.65), kPerHundredth);
    ambient.intensity = Round(rng.Uniform(0.45, 0.6), kPerHundredth);
    scene.lights = {ambient, lamp((d.start() + scene.goal_W) / 2.0, 1.8, 2.5, 0.7, 1.0)};
    return "lit by a lamp";
  }
  ambient.intensity = Round(rng.Uniform(0.25, 0.45), kPerHundredth);
  LightSpec sun;
  sun.type = LightType::kDirectional;
  sun.direction_W = Eigen::Vector3d(Round(rng.Uniform(-0.5, 0.5), kPerHundredth),
                                    Round(rng.Uniform(-0.5, 0.5), kPerHundredth), -1.0)
                        .normalized();
  sun.intensity = Round(rng.Uniform(0.45, 0.7), kPerHundredth);
  scene.lights = {ambient, sun};
  return "lit from above";
}

/// Why the lighting breaks the rule, or "".
std::string LightingProblem(const Scene& scene, bool dim) {
  char text[160];
  if (dim) {
    const AlignedBox2 interior = RoomInterior_W(scene.room);
    for (int i = 0; i < kDimSamples; ++i) {
      for (int j = 0; j < kDimSamples; ++j) {
        const Eigen::Vector2d t(static_cast<double>(i) / (kDimSamples - 1),
                                static_cast<double>(j) / (kDimSamples - 1));
        const Eigen::Vector2d p =
            interior.min_W + (interior.max_W - interior.min_W).cwiseProduct(t);
        if (FloorGrey(scene, p) > kDimFloorGreyMax) {
          std::snprintf(text, sizeof text, "a dim room's floor shows grey %.0f at (%.2f, %.2f)",
                        FloorGrey(scene, p), p.x(), p.y());
          return text;
        }
      }
    }
    return "";
  }
  const Eigen::Vector2d start(scene.robot.start.x_m, scene.robot.start.y_m);
  for (const Eigen::Vector2d& p : {start, scene.goal_W}) {
    if (FloorGrey(scene, p) < kLitFloorGreyMin) {
      std::snprintf(text, sizeof text, "a lit room's floor shows only grey %.0f at (%.2f, %.2f)",
                    FloorGrey(scene, p), p.x(), p.y());
      return text;
    }
  }
  return "";
}

void Finish(Rng& rng, Draft& d) {
  Scene& scene = d.scene;
  scene.noise.seed = rng.Seed();
  scene.noise.image_sigma = Round(rng.Uniform(1.0, 3.0), 10.0);
  scene.noise.odometry.translation_sigma_m = Round(rng.Uniform(0.0, 0.02), kPerThousandth);
  scene.noise.odometry.rotation_sigma_rad = Round(rng.Uniform(0.0, 0.02), kPerThousandth);
  scene.expect = Expectations{};
}

std::string Describe(SceneKind kind, const Draft& d, const std::string& lighting) {
  std::string text = std::string(SceneKindName(kind)) + ": " + d.style + "; " + lighting;
  const FloorSpec& floor = d.scene.room.floor;
  char more[96];
  std::snprintf(more, sizeof more, "; %s floor, contrast %.2f",
                floor.texture == FloorTexture::kTile ? "tile" : "carpet", floor.contrast);
  return text + more;
}

/// The point distance_m along a polyline (its end when it is shorter).
Eigen::Vector2d PointAlong(const std::vector<Eigen::Vector2d>& polyline, double distance_m) {
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    const double leg_m = (polyline[i] - polyline[i - 1]).norm();
    if (leg_m >= distance_m && leg_m > 0.0) {
      return polyline[i - 1] + (polyline[i] - polyline[i - 1]) * (distance_m / leg_m);
    }
    distance_m -= leg_m;
  }
  return polyline.back();
}

std::uint64_t AttemptSeed(SceneKind kind, std::uint64_t seed, int index, int attempt) {
  std::uint64_t s = SplitMix64(seed);
  s = SplitMix64(s ^ static_cast<std::uint64_t>(kind));
  s = SplitMix64(s ^ static_cast<std::uint64_t>(index));
  return SplitMix64(s ^ static_cast<std::uint64_t>(attempt));
}

}  // namespace

std::string_view SceneKindName(SceneKind kind) {
  switch (kind) {
    case SceneKind::kClutter:
      return "clutter";
    case SceneKind::kCorridor:
      return "corridor";
    case SceneKind::kOffice:
      return "office";
    case SceneKind::kMaze:
      return "maze";
    case SceneKind::kDetour:
      return "detour";
    case SceneKind::kEnclosure:
      return "enclosure";
    case SceneKind::kSlalom:
      return "slalom";
    case SceneKind::kAisles:
      return "aisles";
    case SceneKind::kDim:
      return "dim";
  }
  return "?";
}

std::optional<SceneKind> SceneKindFromName(std::string_view name) {
  for (const SceneKind kind : kAllSceneKinds) {
    if (SceneKindName(kind) == name) return kind;
  }
  return std::nullopt;
}

std::string SceneKindNames() {
  std::string names;
  for (const SceneKind kind : kAllSceneKinds) {
    names += (names.empty() ? "" : ", ") + std::string(SceneKindName(kind));
  }
  return names;
}

bool SceneKindGoalReachable(SceneKind kind) { return kind != SceneKind::kEnclosure; }

int MaxCyclesForPath(double length_m, int turns) {
  constexpr double kWholeSlack = 1e-9;
  const int cycles = static_cast<int>(std::ceil(length_m / kCycleLength_m - kWholeSlack)) +
                     kCyclesPerTurn * std::max(0, turns) + kCycleSlack;
  return std::clamp(cycles, kMinGeneratedCycles, kMaxCycles);
}

int MaxCyclesForSearch(double search_length_m) { return MaxCyclesForPath(search_length_m, 0); }

std::string GeneratedSceneName(SceneKind kind, std::uint64_t seed, int index) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%04d", index);
  return std::string(SceneKindName(kind)) + "_" + std::to_string(seed) + "_" + digits;
}

GeneratedScene GenerateScene(SceneKind kind, std::uint64_t seed, int index) {
  if (index < 0 || index > kMaxSceneIndex) {
    throw std::invalid_argument("GenerateScene: index " + std::to_string(index) + " outside [0, " +
                                std::to_string(kMaxSceneIndex) + "]");
  }
  const std::string name = GeneratedSceneName(kind, seed, index);
  const std::string file = name + ".yaml";
  const bool reachable = SceneKindGoalReachable(kind);
  std::string why;
  for (int attempt = 0; attempt < kMaxGenerationAttempts; ++attempt) {
    Rng rng(AttemptSeed(kind, seed, index, attempt));
    Draft d;
    d.scene.name = name;
    DraftKind(kind, rng, d);
    if (!d.failure.empty()) {
      why = d.failure;
      continue;
    }
    Orient(d, rng.Int(0, 3), rng.Chance(0.5));
    const bool dim = kind == SceneKind::kDim || rng.Chance(kDimShare);
    const std::string lighting = Light(rng, d, dim);
    Finish(rng, d);
    d.scene.description = Describe(kind, d, lighting);
    d.scene.expect.goal_reachable = reachable;

    // The rules, on the file's text as the loader reads it.
    Scene scene;
    try {
      scene = ParseScene(FormatSceneYaml(d.scene), file);
    } catch (const SceneError& e) {
      why = std::string("the loader rejects it: ") + e.what();
      continue;
    }
    const Eigen::Vector2d start(scene.robot.start.x_m, scene.robot.start.y_m);
    const double distance_m = (scene.goal_W - start).norm();
    char text[200];
    if (distance_m < kMinGoalDistance_m || distance_m > kMaxGoalDistance_m) {
      std::snprintf(text, sizeof text, "the goal is %.2f m from the start", distance_m);
      why = text;
      continue;
    }
    const double need_m = CentreClearance_m(scene);
    const double start_clear_m = Clearance_m(scene, start);
    const double goal_clear_m = Clearance_m(scene, scene.goal_W);
    if (start_clear_m < need_m || goal_clear_m < need_m) {
      std::snprintf(text, sizeof text,
                    "start and goal are %.3f m and %.3f m from the nearest obstacle or wall, "
                    "under %.2f m",
                    start_clear_m, goal_clear_m, need_m);
      why = text;
      continue;
    }
    if (std::string problem = LightingProblem(scene, dim); !problem.empty()) {
      why = problem;
      continue;
    }
    ReachabilityOptions intent;
    intent.inflate_m = reachable ? kMinGeneratedGap_m / 2.0 : kSealedInflate_m;
    const GroundTruthPath intended = FindGroundTruthPath(scene, intent);
    if (intended.reachable() != reachable ||
        (!reachable && intended.status != ReachabilityStatus::kNoPath)) {
      std::snprintf(text, sizeof text, "with obstacles grown by %.2f m the goal is %s",
                    intent.inflate_m, std::string(ReachabilityStatusName(intended.status)).c_str());
      why = text;
      continue;
    }
    GroundTruthPath truth = FindGroundTruthPath(scene);
    if (truth.reachable() != reachable) {
      why =
          "at the robot's radius the goal is " + std::string(ReachabilityStatusName(truth.status));
      continue;
    }

    // The heading, towards the way to go; the expectations from the ground truth, the comment
    // that explains them, the final text.
    const Eigen::Vector2d aim =
        reachable ? PointAlong(truth.waypoints_W, kHeadingAim_m) : scene.goal_W;
    const double bearing_deg = std::atan2(aim.y() - start.y(), aim.x() - start.x()) / kDegree;
    d.scene.robot.start.yaw_rad =
        std::round(bearing_deg + rng.Uniform(-kHeadingSpread_deg, kHeadingSpread_deg)) * kDegree;
    d.scene.expect.max_cycles = reachable ? MaxCyclesForPath(truth.length_m, truth.turns())
                                          : MaxCyclesForSearch(d.search_length_m);
    char rule[400];
    if (reachable) {
      std::snprintf(rule, sizeof rule,
                    "Ground truth (A*, %.2f m grid, obstacles grown by the robot's %.2f m): "
                    "reachable, shortest path %.2f m with %d turns;\n"
                    "reachable with obstacles grown by %.2f m (every passage on the way at "
                    "least %.2f m wide).\n"
                    "max_cycles = clamp(ceil(%.2f / %.1f) + %d * %d + %d, %d, %d) = %d.",
                    truth.resolution_m, truth.inflate_m, truth.length_m, truth.turns(),
                    intent.inflate_m, kMinGeneratedGap_m, truth.length_m, kCycleLength_m,
                    kCyclesPerTurn, truth.turns(), kCycleSlack, kMinGeneratedCycles, kMaxCycles,
                    d.scene.expect.max_cycles);
    } else {
      std::snprintf(rule, sizeof rule,
                    "Ground truth (A*, %.2f m grid, obstacles grown by the robot's %.2f m): "
                    "unreachable (%s),\n"
                    "and still with obstacles grown by only %.2f m.\n"
                    "max_cycles = clamp(ceil(%.2f / %.1f) + %d, %d, %d) = %d (the way to the "
                    "goal and round the enclosure).",
                    truth.resolution_m, truth.inflate_m,
                    std::string(ReachabilityStatusName(truth.status)).c_str(), intent.inflate_m,
                    d.search_length_m, kCycleLength_m, kCycleSlack, kMinGeneratedCycles, kMaxCycles,
                    d.scene.expect.max_cycles);
    }
    char header[160];
    std::snprintf(header, sizeof header,
                  "Generated by fbn scene generate: kind %s, seed %llu, index %d (candidate %d).",
                  std::string(SceneKindName(kind)).c_str(), static_cast<unsigned long long>(seed),
                  index, attempt + 1);
    GeneratedScene out;
    out.kind = kind;
    out.seed = seed;
    out.index = index;
    out.attempts = attempt + 1;
    out.name = name;
    out.yaml =
        FormatSceneYaml(d.scene, std::string(header) + "\n" + d.scene.description + "\n" + rule);
    out.scene = ParseScene(out.yaml, file);
    out.truth = std::move(truth);
    return out;
  }
  throw SceneGenerationError("cannot generate a " + std::string(SceneKindName(kind)) +
                             " scene for seed " + std::to_string(seed) + ", index " +
                             std::to_string(index) + ": " + std::to_string(kMaxGenerationAttempts) +
                             " candidates drawn, the last rejected because " + why);
}

}  // namespace fbn::sim
