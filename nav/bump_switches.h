#pragma once
/// @file
/// The B12's six bump switches on its skirt: a fact of the robot, shared by the simulated B12
/// (sim/world.h), the HAL's bump events (robot/hal/hal.h) and the navigator, which backs away
/// from the side that touched.
///
/// Switch i is centred at bearing i·kBumpSwitchSpacing_rad (60°), counter-clockwise from the
/// skirt's x axis (the start heading), and covers ±30° around it.

#include <array>
#include <numbers>
#include <string_view>

namespace fbn::nav {

inline constexpr int kBumpSwitchCount = 6;
inline constexpr std::array<std::string_view, kBumpSwitchCount> kBumpSwitchNames = {
    "front", "front_left", "rear_left", "rear", "rear_right", "front_right"};
/// The angle between neighbouring switches' centres.
inline constexpr double kBumpSwitchSpacing_rad = 2.0 * std::numbers::pi / kBumpSwitchCount;

}  // namespace fbn::nav
