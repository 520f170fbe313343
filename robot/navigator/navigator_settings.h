#pragma once
/// @file
/// The navigator's settings as data: NavigatorOptions and its stages' options read from and
/// written to a YAML file (`fbn run|suite|navigate --navigator FILE`, `fbn navigator defaults`;
/// docs/navigator-settings.md), and as JSON for metrics.json.
///
/// The file is a map of the fields of NavigatorOptions, each key the field's name; the stages'
/// options (flow, floor_motion, depth, obstacles, floor_layer, enlargement, rcm, floor_memory,
/// contacts) are nested maps of theirs (their VisitFields). Every key is optional: a missing one
/// keeps the value of the base the file is read over. Numbers are written in the shortest form
/// that reads back to the same double, so a written file read back gives the same options, bit
/// for bit.

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "robot/navigator/navigator.h"

namespace fbn::robot {

/// A bad settings file. what() holds every problem, one per line, each as
/// "FILE:LINE:COLUMN: KEY: what is wrong" (KEY dotted for the stages' options: "depth.max_depth_m";
/// "FILE: …" alone when the key is not in the file, e.g. a default the file's values contradict).
class NavigatorSettingsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The settings file of `options`: a comment naming where each key is documented, then every
/// key. ParseNavigatorSettings(NavigatorSettingsYaml(o), …) == o field by field.
std::string NavigatorSettingsYaml(const NavigatorOptions& options);

/// Reads settings text (a YAML map, or empty) over `base`, `name` standing for the file in
/// messages. Throws NavigatorSettingsError for text that does not parse, an unknown or repeated
/// key (with a near miss suggested), a value of the wrong kind (numbers and booleans must be
/// plain scalars: `0.5`, `true`; integers have no fraction; a stage's key needs a map), and for
/// options NavigatorOptions::Problems() rejects.
NavigatorOptions ParseNavigatorSettings(const std::string& text, const std::string& name,
                                        const NavigatorOptions& base = {});

/// ParseNavigatorSettings of a file (a regular file of at most nav::kMaxTextFileBytes); a file
/// that cannot be read is a NavigatorSettingsError naming it and the reason.
NavigatorOptions LoadNavigatorSettings(const std::string& path, const NavigatorOptions& base = {});

/// The options as a JSON object with the file's keys and nesting (the preconditioner by its
/// file name), for metrics.json.
nlohmann::json NavigatorSettingsJson(const NavigatorOptions& options);

}  // namespace fbn::robot
