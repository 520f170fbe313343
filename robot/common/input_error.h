#pragma once
/// @file
/// The fbn program's exit-code contract and its bad-input exception, shared by the commands
/// (robot/cli/) and the pieces they use to check input (robot/output/, robot/eval/).
///
/// Exit codes: 0 success; 2 bad input (arguments, scene files, images, motion scripts, an output
/// path that cannot be used) with a message naming what and where; 1 an internal or device
/// failure. Bad input is reported by throwing InputError (or fbn::sim::SceneError), which main()
/// maps to 2.

#include <stdexcept>

namespace fbn::robot {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;

/// Bad input from the user: a message that names what and where.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace fbn::robot
