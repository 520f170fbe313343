#pragma once
/// @file
/// Scenes by the hundred: a seeded generator of scene files (docs/scene-format.md, "Generated
/// scenes") of several kinds — clutter, corridors, offices, mazes, detours, enclosures, slaloms,
/// warehouse aisles and dim rooms — each verified against the ground truth before it is handed
/// out (sim/reachability.h).
///
/// Determinism: a scene depends on (kind, seed, index) alone. Every candidate draws from its
/// own std::mt19937_64 seeded from the four of (kind, seed, index, attempt) through SplitMix64,
/// and maps the engine's raw output to numbers itself (no <random> distribution, whose output
/// the standard leaves to the library), so the same arguments give the same bytes anywhere.
///
/// The rules every generated scene keeps (checked on the file's text as ParseScene() reads it):
///   - the goal is kMinGoalDistance_m to kMaxGoalDistance_m from the start;
///   - the robot's centre at the start and at the goal is at least robot.radius_m +
///     kGeneratedClearance_m from every footprint and wall;
///   - a kind whose goal is reachable is reachable with obstacles and walls grown by
///     kMinGeneratedGap_m / 2 (every passage on some way to the goal is at least
///     kMinGeneratedGap_m wide); a kind whose goal is unreachable stays unreachable with them
///     grown by only kSealedInflate_m (every gap is far narrower than the robot);
///   - A* at the robot's radius (FindGroundTruthPath with the defaults) agrees with
///     expect.goal_reachable, and expect.max_cycles follows MaxCyclesForPath() or
///     MaxCyclesForSearch();
///   - lit rooms show the floor at grey ≥ kLitFloorGreyMin at the start and the goal; dim rooms
///     at most kDimFloorGreyMax everywhere (the Lambertian model of docs/scene-format.md).
/// A candidate that breaks a rule is drawn again, at most kMaxGenerationAttempts times.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sim/reachability.h"
#include "sim/scene.h"

namespace fbn::sim {

enum class SceneKind {
  kClutter,    ///< mixed boxes, cylinders and spheres strewn between start and goal
  kCorridor,   ///< a straight corridor of boxes sealed to the walls: the only way through
  kOffice,     ///< a partition wall across the room with one door off the straight line
  kMaze,       ///< a grid maze of wall segments (a perfect maze, some walls removed)
  kDetour,     ///< a long straight, L- or U-shaped wall across the straight line
  kEnclosure,  ///< the goal inside a closed pen, ring or sealed part of the room: unreachable
  kSlalom,     ///< staggered barriers from alternating sides: a zig-zag way
  kAisles,     ///< warehouse shelves in rows with aisles and cross-aisles
  kDim,        ///< a few obstacles in a room lit by one weak lamp
};

inline constexpr SceneKind kAllSceneKinds[] = {
    SceneKind::kClutter, SceneKind::kCorridor, SceneKind::kOffice,
    SceneKind::kMaze,    SceneKind::kDetour,   SceneKind::kEnclosure,
    SceneKind::kSlalom,  SceneKind::kAisles,   SceneKind::kDim};

/// "clutter", "corridor", "office", "maze", "detour", "enclosure", "slalom", "aisles", "dim".
std::string_view SceneKindName(SceneKind kind);
/// The kind of a name SceneKindName() gives; nullopt for any other text.
std::optional<SceneKind> SceneKindFromName(std::string_view name);
/// "clutter, corridor, ..., dim", for messages.
std::string SceneKindNames();
/// Whether the kind's goal is reachable (false only for kEnclosure).
bool SceneKindGoalReachable(SceneKind kind);

/// @name The generator's rules (see the file comment)
/// @{
inline constexpr double kMinGoalDistance_m = 2.0;
inline constexpr double kMaxGoalDistance_m = 8.0;
/// The robot's disc at the start and the goal stays this far from every footprint and wall.
inline constexpr double kGeneratedClearance_m = 0.25;
/// The narrowest passage on the way to a reachable goal.
inline constexpr double kMinGeneratedGap_m = 0.5;
/// Unreachable goals stay unreachable with obstacles grown by this (the robot's radius is 0.17).
inline constexpr double kSealedInflate_m = 0.12;
/// Floor grey (8-bit) of lit rooms at the start and the goal, at least; of dim rooms, at most.
inline constexpr double kLitFloorGreyMin = 60.0;
inline constexpr double kDimFloorGreyMax = 30.0;
/// expect.max_cycles: one cycle per kCycleLength_m of the shortest path, kCyclesPerTurn per turn
/// of it, kCycleSlack more, at least kMinGeneratedCycles, at most kMaxCycles.
inline constexpr double kCycleLength_m = 0.5;
inline constexpr int kCyclesPerTurn = 2;
inline constexpr int kCycleSlack = 10;
inline constexpr int kMinGeneratedCycles = 20;
/// Candidates drawn for one scene before the generator gives up.
inline constexpr int kMaxGenerationAttempts = 200;
/// The largest scene index (names carry four digits).
inline constexpr int kMaxSceneIndex = 9999;
/// @}

/// expect.max_cycles of a reachable scene whose shortest path (A* at the robot's radius) is
/// length_m long with `turns` turns: clamp(⌈length_m / kCycleLength_m⌉ + kCyclesPerTurn·turns +
/// kCycleSlack, kMinGeneratedCycles, kMaxCycles). A navigator that drives half a metre a cycle
/// along the shortest way has kCycleSlack cycles and two per turn to spare.
int MaxCyclesForPath(double length_m, int turns);
/// expect.max_cycles of an unreachable scene: a sound "no path" needs the enclosure seen from
/// every side, so search_length_m is the straight distance to the goal plus the way round the
/// enclosure (its bounding box grown by the robot's radius and half a metre of view, or twice a
/// sealing partition): clamp(⌈search_length_m / kCycleLength_m⌉ + kCycleSlack,
/// kMinGeneratedCycles, kMaxCycles).
int MaxCyclesForSearch(double search_length_m);

/// One generated scene.
struct GeneratedScene {
  SceneKind kind = SceneKind::kClutter;
  std::uint64_t seed = 0;
  int index = 0;
  int attempts = 0;       ///< candidates drawn, this one included
  std::string name;       ///< GeneratedSceneName(); also the scene's name
  std::string yaml;       ///< the file's text
  Scene scene;            ///< ParseScene(yaml, name + ".yaml")
  GroundTruthPath truth;  ///< FindGroundTruthPath(scene): A* at the robot's radius
};

/// No candidate met the rules within kMaxGenerationAttempts; names the kind, seed, index and
/// the last candidate's failure. A bug of the generator, not bad input.
class SceneGenerationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "KIND_SEED_INDEX" with the index in four digits: "maze_1_0007".
std::string GeneratedSceneName(SceneKind kind, std::uint64_t seed, int index);

/// Generates scene `index` of `seed` of the given kind. Throws std::invalid_argument unless
/// 0 ≤ index ≤ kMaxSceneIndex, SceneGenerationError when no candidate met the rules.
GeneratedScene GenerateScene(SceneKind kind, std::uint64_t seed, int index);

}  // namespace fbn::sim
