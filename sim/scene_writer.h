#pragma once
/// @file
/// Writes a Scene as a scene file (docs/scene-format.md) that ParseScene() reads back to the same
/// scene: every key is written, defaults included, so the file alone defines the scene.
///
/// Numbers are written in the shortest form that reads back to the same double (std::to_chars);
/// angles are converted to degrees (the file's unit) and rounded to 10⁻⁹ degree, so a scene read
/// from a file with whole degrees writes whole degrees again. Strings are plain when they are a
/// simple word (letters, digits, '_'; not true, null, ...), else double-quoted with YAML escapes.
/// Layout: block maps at the top, one flow map per light and per obstacle. The output depends on
/// the scene alone (no locale, no time): the same scene gives the same bytes.

#include <string>
#include <string_view>

#include "sim/scene.h"

namespace fbn::sim {

/// The scene as YAML text. `header_comment` (may hold several lines) is written first, each line
/// as a "# " comment.
std::string FormatSceneYaml(const Scene& scene, std::string_view header_comment = {});

}  // namespace fbn::sim
