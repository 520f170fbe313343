/// @file
/// ParseScene(): the YAML scene format of docs/scene-format.md, read with yaml-cpp and checked
/// field by field. Every problem is collected with the file position of the offending node and
/// its key path; at the end one SceneError lists them all, sorted by position.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "nav/calibration.h"
#include "nav/input_file.h"
#include "sim/scene.h"
#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
/// Slack for "lies inside" checks, so a footprint may touch a wall face exactly.
constexpr double kGeometrySlack_m = 1e-9;
/// Keys at most this many edits from a known key get a "did you mean" hint.
constexpr std::size_t kMaxSuggestionEdits = 2;
/// Significant digits of computed numbers in messages.
constexpr int kMessageDigits = 4;

/// yaml-cpp's tag of a plain (unquoted, untagged) scalar; quoted scalars get "!", explicitly
/// tagged ones their tag. A verbatim tag !<?> also reads "?", so the reader looks at the text too.
constexpr std::string_view kPlainScalarTag = "?";
constexpr std::string_view kQuotedScalarTag = "!";

/// The lights a scene gets when it lists none (docs/scene-format.md).
constexpr double kDefaultAmbientIntensity = 0.35;
constexpr double kDefaultDirectionalIntensity = 0.65;
const Eigen::Vector3d kDefaultLightDirection_W = Eigen::Vector3d(0.3, 0.2, -1.0).normalized();

std::string FormatNumber(double value) {
  std::ostringstream out;
  out.precision(kMessageDigits);
  out << value;
  return out.str();
}

std::string FormatPoint(const Eigen::Vector2d& p) {
  return "(" + FormatNumber(p.x()) + ", " + FormatNumber(p.y()) + ")";
}

std::string FormatInterval(double lo, double hi) {
  return "[" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]";
}

std::string FormatBox(const AlignedBox2& box) {
  return "x ∈ " + FormatInterval(box.min_W.x(), box.max_W.x()) + " m, y ∈ " +
         FormatInterval(box.min_W.y(), box.max_W.y()) + " m";
}

std::string JoinWords(const std::vector<std::string_view>& words) {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : ", ") + std::string(w);
  return out;
}

/// A tag as a file spells it: "tag:yaml.org,2002:seq" is "!!seq".
std::string ShortTag(const std::string& tag) {
  constexpr std::string_view kCoreTagPrefix = "tag:yaml.org,2002:";
  if (tag.rfind(kCoreTagPrefix, 0) == 0) return "!!" + tag.substr(kCoreTagPrefix.size());
  return tag;
}

/// How a node reads in a message: "-0.3", "the string \"big\"", "a list of 3 items"…
std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      if (node.Tag() == kPlainScalarTag) return node.Scalar();
      if (node.Tag() == kQuotedScalarTag) return "the string \"" + node.Scalar() + "\"";
      return node.Scalar() + " tagged " + ShortTag(node.Tag());
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node.size()) + (node.size() == 1 ? " item" : " items");
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing (an empty value)";
}

/// The offset of the first byte of `text` that does not belong to a well-formed UTF-8 sequence
/// (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF); nullopt when it is all
/// UTF-8.
std::optional<std::size_t> FirstNonUtf8Byte(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto b0 = static_cast<unsigned char>(text[i]);
    if (b0 < 0x80) {
      ++i;
      continue;
    }
    // The sequence length and the range of its second byte (the first continuation byte).
    std::size_t length = 0;
    unsigned char lo = 0x80;
    unsigned char hi = 0xBF;
    if (b0 >= 0xC2 && b0 <= 0xDF) {
      length = 2;
    } else if (b0 >= 0xE0 && b0 <= 0xEF) {
      length = 3;
      if (b0 == 0xE0) lo = 0xA0;  // no overlong forms
      if (b0 == 0xED) hi = 0x9F;  // no surrogates
    } else if (b0 >= 0xF0 && b0 <= 0xF4) {
      length = 4;
      if (b0 == 0xF0) lo = 0x90;  // no overlong forms
      if (b0 == 0xF4) hi = 0x8F;  // nothing above U+10FFFF
    } else {
      return i;
    }
    if (i + length > text.size()) return i;
    for (std::size_t k = 1; k < length; ++k) {
      const auto b = static_cast<unsigned char>(text[i + k]);
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return i;
    }
    i += length;
  }
  return std::nullopt;
}

/// A value in the file: its node, where to point at it, and its key path ("obstacles[2].size_m").
struct Field {
  YAML::Node node;
  YAML::Mark mark;
  std::string path;
};

std::string ChildPath(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string ItemPath(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

/// Where a node is; for a node without a position (an empty document) the file's start.
YAML::Mark MarkOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? YAML::Mark() : mark;
}

/// The text of the first entry named `key` of a map, when it is a scalar. Never uses yaml-cpp's
/// operator[]: on a const node that lacks the key it returns an invalid ("zombie") node whose
/// every query throws YAML::InvalidNode.
std::optional<std::string> ScalarEntry(const YAML::Node& map, std::string_view key) {
  if (!map.IsMap()) return std::nullopt;
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (it->first.IsScalar() && it->first.Scalar() == key) {
      if (it->second.IsScalar()) return it->second.Scalar();
      return std::nullopt;
    }
  }
  return std::nullopt;
}

struct Problem {
  int line = 1;  ///< 1-based
  int column = 1;
  std::string text;
};

/// Collects problems; Throw() raises them as one SceneError.
class Diagnostics {
 public:
  explicit Diagnostics(std::string source) : source_(std::move(source)) {}

  void Report(const YAML::Mark& mark, const std::string& path, const std::string& message) {
    Problem p;
    p.line = mark.is_null() ? 1 : mark.line + 1;
    p.column = mark.is_null() ? 1 : mark.column + 1;
    p.text = source_ + ":" + std::to_string(p.line) + ":" + std::to_string(p.column) + ": " +
             (path.empty() ? "" : path + ": ") + message;
    problems_.push_back(std::move(p));
  }

  std::size_t count() const { return problems_.size(); }

  [[noreturn]] void Throw() {
    std::stable_sort(problems_.begin(), problems_.end(), [](const Problem& a, const Problem& b) {
      return std::pair(a.line, a.column) < std::pair(b.line, b.column);
    });
    std::vector<std::string> lines;
    lines.reserve(problems_.size());
    for (auto& p : problems_) lines.push_back(std::move(p.text));
    throw SceneError(std::move(lines));
  }

 private:
  std::string source_;
  std::vector<Problem> problems_;
};

/// An admissible range for a number, with the words a message uses for it.
struct NumberRule {
  std::string expected;  ///< "a positive number"
  std::string unit;      ///< "metres"; empty for dimensionless
  double lo = -kInfinity;
  double hi = kInfinity;
  bool lo_closed = false;
  bool hi_closed = false;

  bool Admits(double v) const {
    return (lo_closed ? v >= lo : v > lo) && (hi_closed ? v <= hi : v < hi);
  }
  std::string Expectation() const { return expected + (unit.empty() ? "" : " (" + unit + ")"); }
};

NumberRule AnyNumber(std::string unit) { return {"a number", std::move(unit)}; }
NumberRule UnitInterval() { return {"a number in [0, 1]", "", 0.0, 1.0, true, true}; }
/// [lo, hi].
NumberRule Between(double lo, double hi, std::string unit) {
  return {"a number in " + FormatInterval(lo, hi), std::move(unit), lo, hi, true, true};
}
/// (0, hi].
NumberRule PositiveAtMost(double hi, std::string unit) {
  return {"a number in (0, " + FormatNumber(hi) + "]", std::move(unit), 0.0, hi, false, true};
}
/// A length of the scene: [kMinLength_m, hi] metres.
NumberRule Length(double hi = kMaxLength_m) { return Between(kMinLength_m, hi, "metres"); }
/// A coordinate of a light: [−kMaxLength_m, kMaxLength_m] metres.
NumberRule Coordinate() { return Between(-kMaxLength_m, kMaxLength_m, "metres"); }

/// Reads values and reports what is wrong with them. Every reader returns nullopt after
/// reporting a problem, so callers keep defaults and carry on.
class Reader {
 public:
  /// text is the YAML text the nodes come from (for the explicit-tag check).
  Reader(Diagnostics& diagnostics, std::string_view text) : d_(diagnostics), text_(text) {}

  Diagnostics& diagnostics() { return d_; }

  void Report(const Field& f, const std::string& message) { d_.Report(f.mark, f.path, message); }

  std::optional<double> Number(const Field& f, const NumberRule& rule) {
    const std::optional<double> v = ParseDouble(f.node);
    if (!v) {
      Report(f, "expected " + rule.Expectation() + ", found " + DescribeValue(f.node));
      return std::nullopt;
    }
    if (!rule.Admits(*v)) {
      Report(f, "expected " + rule.Expectation() + ", found " + f.node.Scalar());
      return std::nullopt;
    }
    return v;
  }

  /// An integer in [lo, hi].
  std::optional<long long> Integer(const Field& f, long long lo, long long hi,
                                   const std::string& expected) {
    long long v = 0;
    if (!IsPlainScalar(f.node) || !ParseWhole(f.node.Scalar(), v) || v < lo || v > hi) {
      Report(f, "expected " + expected + ", found " + DescribeValue(f.node));
      return std::nullopt;
    }
    return v;
  }

  std::optional<std::uint64_t> Seed(const Field& f) {
    std::uint64_t v = 0;
    if (!IsPlainScalar(f.node) || !ParseWhole(f.node.Scalar(), v)) {
      Report(f, "expected a seed, an integer in [0, 2^64 − 1], found " + DescribeValue(f.node));
      return std::nullopt;
    }
    return v;
  }

  std::optional<bool> Bool(const Field& f) {
    if (IsPlainScalar(f.node)) {
      const std::string& s = f.node.Scalar();
      if (s == "true" || s == "True" || s == "TRUE") return true;
      if (s == "false" || s == "False" || s == "FALSE") return false;
    }
    Report(f, "expected true or false, found " + DescribeValue(f.node));
    return std::nullopt;
  }

  /// A string of well-formed UTF-8 (the scene's names and description go into JSON and HTML).
  std::optional<std::string> Text(const Field& f) {
    if (!f.node.IsScalar()) {
      Report(f, "expected a string, found " + Describe(f.node));
      return std::nullopt;
    }
    const std::string& text = f.node.Scalar();
    if (const std::optional<std::size_t> bad = FirstNonUtf8Byte(text)) {
      Report(f, "expected UTF-8 text, found a byte that is not UTF-8 at offset " +
                    std::to_string(*bad) + " of the string");
      return std::nullopt;
    }
    return text;
  }

  template <typename E>
  std::optional<E> Enum(const Field& f, const std::vector<std::pair<std::string_view, E>>& names) {
    if (f.node.IsScalar()) {
      for (const auto& [name, value] : names) {
        if (f.node.Scalar() == name) return value;
      }
    }
    std::vector<std::string_view> words;
    for (const auto& entry : names) words.push_back(entry.first);
    Report(f, "expected one of " + JoinWords(words) + ", found " + Describe(f.node));
    return std::nullopt;
  }

  /// A list of exactly n numbers, each checked against rule; components names them ("[x, y]").
  std::optional<Eigen::VectorXd> Numbers(const Field& f, int n, const NumberRule& rule,
                                         const std::string& components) {
    const std::string list = "a list of " + std::to_string(n) + " numbers " + components;
    if (!f.node.IsSequence()) {
      Report(f, "expected " + list + (rule.unit.empty() ? "" : " (" + rule.unit + ")") +
                    ", found " + Describe(f.node));
      return std::nullopt;
    }
    if (f.node.size() != static_cast<std::size_t>(n)) {
      Report(f, "expected " + list + ", found " + Describe(f.node));
      return std::nullopt;
    }
    Eigen::VectorXd out(n);
    bool ok = true;
    for (int i = 0; i < n; ++i) {
      const YAML::Node item = f.node[static_cast<std::size_t>(i)];
      const Field item_field{item, MarkOf(item), ItemPath(f.path, static_cast<std::size_t>(i))};
      const std::optional<double> v = Number(item_field, rule);
      if (v) {
        out[i] = *v;
      } else {
        ok = false;
      }
    }
    if (!ok) return std::nullopt;
    return out;
  }

 private:
  /// A scalar without quotes and without a tag. yaml-cpp gives a verbatim tag !<?> the plain
  /// tag "?", so the text at the node's position (where its properties start) must not hold one.
  bool IsPlainScalar(const YAML::Node& node) const {
    return node.IsScalar() && node.Tag() == kPlainScalarTag && !HasExplicitTag(node);
  }

  /// Whether the node's properties in the text (an anchor &name and a tag !..., in either
  /// order) include a tag. Marks count bytes of the UTF-8 text after a byte-order mark; a file in
  /// UTF-16 or UTF-32 (yaml-cpp converts it) is not looked at.
  bool HasExplicitTag(const YAML::Node& node) const {
    constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";
    const bool utf8 =
        text_.size() < 2 || (text_[0] != '\0' && text_[1] != '\0' &&
                             text_.substr(0, 2) != "\xFE\xFF" && text_.substr(0, 2) != "\xFF\xFE");
    const YAML::Mark mark = node.Mark();
    if (!utf8 || mark.is_null() || mark.pos < 0) return false;
    const std::size_t bom = text_.substr(0, kUtf8Bom.size()) == kUtf8Bom ? kUtf8Bom.size() : 0;
    std::size_t at = bom + static_cast<std::size_t>(mark.pos);
    const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    for (int property = 0; property < 2 && at < text_.size(); ++property) {
      if (text_[at] == '!') return true;
      if (text_[at] != '&') return false;
      while (at < text_.size() && !is_space(text_[at])) ++at;
      while (at < text_.size() && is_space(text_[at])) ++at;
    }
    return false;
  }

  /// Describe(), saying so when a scalar that looks plain carries an explicit tag.
  std::string DescribeValue(const YAML::Node& node) const {
    if (node.IsScalar() && node.Tag() == kPlainScalarTag && HasExplicitTag(node)) {
      return node.Scalar() + " with an explicit tag";
    }
    return Describe(node);
  }

  template <typename T>
  static bool ParseWhole(std::string_view text, T& value) {
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value);
    return ec == std::errc() && ptr == end && !text.empty();
  }

  std::optional<double> ParseDouble(const YAML::Node& node) const {
    double v = 0.0;
    if (!IsPlainScalar(node) || !ParseWhole(node.Scalar(), v) || !std::isfinite(v)) {
      return std::nullopt;
    }
    return v;
  }

  Diagnostics& d_;
  std::string_view text_;
};

/// A map in the file. Construction reports a non-map, non-string keys, duplicate keys and keys
/// not in `known`; keys in `inapplicable` get a message saying they do not apply to `kind`.
class MapView {
 public:
  MapView(Reader& reader, const Field& f, std::vector<std::string_view> known,
          std::vector<std::string_view> inapplicable = {}, std::string kind = {})
      : reader_(reader), field_(f), known_(std::move(known)) {
    if (!f.node.IsMap()) {
      reader_.Report(
          f, "expected a map with keys " + JoinWords(known_) + ", found " + Describe(f.node));
      return;
    }
    ok_ = true;
    std::vector<std::pair<std::string, YAML::Mark>> seen;
    for (auto it = f.node.begin(); it != f.node.end(); ++it) {
      const YAML::Node key = it->first;
      if (!key.IsScalar()) {
        reader_.Report({key, MarkOf(key), f.path}, "expected a key name, found " + Describe(key));
        continue;
      }
      const std::string& name = key.Scalar();
      const std::string path = ChildPath(f.path, name);
      const Field key_field{key, MarkOf(key), path};
      const auto earlier =
          std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == name; });
      if (earlier != seen.end()) {
        reader_.Report(key_field, "duplicate key '" + name + "' (first given at line " +
                                      std::to_string(earlier->second.line + 1) + ")");
        continue;
      }
      seen.emplace_back(name, MarkOf(key));
      if (std::find(known_.begin(), known_.end(), name) != known_.end()) {
        // A key with no value points at its key: yaml-cpp puts an empty value's mark on the next
        // token, often on the next line.
        const YAML::Node value = it->second;
        entries_.push_back({value, value.IsNull() ? MarkOf(key) : MarkOf(value), path});
        continue;
      }
      const std::string where = f.path.empty() ? "at the top level" : "in " + f.path;
      if (std::find(inapplicable.begin(), inapplicable.end(), name) != inapplicable.end()) {
        reader_.Report(key_field, "key '" + name + "' does not apply to " + kind + " " + where +
                                      "; keys of " + kind + ": " + JoinWords(known_));
        continue;
      }
      reader_.Report(key_field, "unknown key '" + name + "' " + where + Suggestion(name) +
                                    "; known keys: " + JoinWords(known_));
    }
  }

  bool ok() const { return ok_; }
  const Field& field() const { return field_; }

  std::optional<Field> Optional(std::string_view key) const {
    for (const auto& e : entries_) {
      if (e.path == ChildPath(field_.path, key)) return e;
    }
    return std::nullopt;
  }

  /// Reports a missing key at the map's own position; `what` says what the key holds.
  std::optional<Field> Required(std::string_view key, const std::string& what) const {
    if (!ok_) return std::nullopt;
    std::optional<Field> f = Optional(key);
    if (!f) {
      const std::string where = field_.path.empty() ? "at the top level" : "in " + field_.path;
      reader_.Report(
          {field_.node, field_.mark, ChildPath(field_.path, key)},
          "missing required key '" + std::string(key) + "' " + where + " (" + what + ")");
    }
    return f;
  }

 private:
  std::string Suggestion(const std::string& name) const {
    std::string best;
    std::size_t best_edits = kMaxSuggestionEdits + 1;
    for (const auto& k : known_) {
      // A known key that is this one plus a unit suffix: the unit was left out.
      if (k.size() > name.size() && k.substr(0, name.size()) == name && k[name.size()] == '_') {
        return " (did you mean '" + std::string(k) + "'? keys name their unit)";
      }
    }
    for (const auto& k : known_) {
      const std::size_t edits = nav::EditDistance(name, k);
      if (edits < best_edits && edits < k.size()) {
        best_edits = edits;
        best = k;
      }
    }
    return best.empty() ? "" : " (did you mean '" + best + "'?)";
  }

  Reader& reader_;
  Field field_;
  std::vector<std::string_view> known_;
  std::vector<Field> entries_;
  bool ok_ = false;
};

/// Positions of the values the cross-field checks talk about.
struct Marks {
  std::optional<Field> wall_thickness;
  std::optional<Field> start;
  std::optional<Field> goal;
  std::optional<Field> camera_model;
  std::optional<Field> camera_forward;
  std::vector<std::optional<Field>> obstacle_position;  ///< per obstacle
  std::vector<std::optional<Field>> obstacle_name;
};

/// Which parts were read without problems, so cross-field checks do not pile up on them.
struct Validity {
  bool room_size = false;
  bool walls = false;
  bool start = false;
  bool robot_radius = false;
  bool goal = false;
  bool resolution = false;
  std::vector<bool> obstacle;
};

/// Runs `read` and tells whether it reported nothing.
template <typename F>
bool Clean(Diagnostics& d, F&& read) {
  const std::size_t before = d.count();
  read();
  return d.count() == before;
}

/// Where each document of a YAML stream starts, found without building the documents.
struct DocumentScan {
  std::vector<YAML::Mark> starts;
  /// Set when the parser began a document where the previous one began: it consumed nothing.
  std::optional<YAML::Mark> stalled;
};

/// Notes where documents start and ignores the rest.
class DocumentStarts final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

  std::vector<YAML::Mark> starts;
};

/// The documents of the text. Not YAML::LoadAll: in yaml-cpp 0.7 it loops for ever, allocating
/// a null document per turn, on a token that cannot begin a node (a file holding only ","): the
/// parser reports a document without consuming the token (jbeder/yaml-cpp#1040, fixed upstream by
/// #1319). Here the scan stops at the first document that begins where the previous one did.
/// Throws what yaml-cpp's parser throws.
DocumentScan ScanDocuments(const std::string& text) {
  std::istringstream stream(text);
  YAML::Parser parser(stream);
  DocumentStarts handler;
  DocumentScan scan;
  while (parser.HandleNextDocument(handler)) {
    const std::size_t n = handler.starts.size();
    if (n >= 2 && handler.starts[n - 1].pos == handler.starts[n - 2].pos) {
      scan.stalled = handler.starts[n - 1];
      break;
    }
  }
  scan.starts = handler.starts;
  return scan;
}

class SceneReader {
 public:
  SceneReader(Diagnostics& diagnostics, std::string_view text)
      : d_(diagnostics), r_(diagnostics, text) {}

  /// The camera block of a file laid out as a scene file (a scene file itself, or one holding
  /// only `camera:`), checked as a scene's: the model known at its resolution.
  CameraMountSpec ReadCameraFile(const Field& root_field) {
    Scene scene;
    const MapView root(r_, root_field,
                       {"name", "description", "room", "lights", "obstacles", "robot", "camera",
                        "goal", "noise", "expect"});
    if (!root.ok()) return scene.camera;
    if (auto f = root.Required("camera",
                               "a map with model, resolution, height_m, tilt_deg, forward_m")) {
      ReadCamera(*f, scene.camera);
    }
    CheckCamera(scene);
    return scene.camera;
  }

  Scene Read(const Field& root_field) {
    Scene scene;
    const MapView root(r_, root_field,
                       {"name", "description", "room", "lights", "obstacles", "robot", "camera",
                        "goal", "noise", "expect"});
    if (!root.ok()) return scene;

    if (auto f = root.Required("name", "the scene's name, a string")) {
      if (auto v = r_.Text(*f)) {
        if (v->empty()) r_.Report(*f, "expected a non-empty name, found an empty string");
        scene.name = *v;
      }
    }
    if (auto f = root.Optional("description")) {
      if (auto v = r_.Text(*f)) scene.description = *v;
    }
    if (auto f = root.Required("room", "a map with size_m, floor and walls")) {
      ReadRoom(*f, scene.room);
    }
    if (auto f = root.Optional("lights")) {
      ReadLights(*f, scene.lights);
    } else {
      scene.lights = DefaultLights();
    }
    if (auto f = root.Optional("obstacles")) ReadObstacles(*f, scene.obstacles);
    if (auto f = root.Required("robot",
                               "a map with start and optional radius_m, height_m, "
                               "mass_kg, limits")) {
      ReadRobot(*f, scene.robot);
    }
    if (auto f = root.Optional("camera")) ReadCamera(*f, scene.camera);
    if (auto f = root.Required("goal", "a map {x_m, y_m}, the goal position in W")) {
      marks_.goal = f;
      valid_.goal = Clean(d_, [&] { ReadGoal(*f, scene.goal_W); });
    }
    if (auto f = root.Optional("noise")) ReadNoise(*f, scene.noise);
    if (auto f = root.Optional("expect")) ReadExpectations(*f, scene.expect);

    CheckCamera(scene);
    CheckGeometry(scene);
    return scene;
  }

 private:
  static std::vector<LightSpec> DefaultLights() {
    LightSpec ambient;
    ambient.type = LightType::kAmbient;
    ambient.intensity = kDefaultAmbientIntensity;
    LightSpec sun;
    sun.type = LightType::kDirectional;
    sun.intensity = kDefaultDirectionalIntensity;
    sun.direction_W = kDefaultLightDirection_W;
    return {ambient, sun};
  }

  void ReadRoom(const Field& f, RoomSpec& room) {
    const MapView m(r_, f, {"size_m", "floor", "walls"});
    if (auto s = m.Required("size_m", "[x, y], the room's extent in metres")) {
      if (auto v = r_.Numbers(*s, 2, Length(kMaxRoomSide_m), "[x, y]")) {
        room.size_x_m = (*v)[0];
        room.size_y_m = (*v)[1];
        valid_.room_size = true;
      }
    }
    if (auto s = m.Optional("floor")) ReadFloor(*s, room.floor);
    if (auto s = m.Optional("walls")) {
      room.walls = WallSpec{};
      valid_.walls = Clean(d_, [&] { ReadWalls(*s, *room.walls); });
    }
  }

  void ReadFloor(const Field& f, FloorSpec& floor) {
    const MapView m(r_, f, {"texture", "seed", "tile_size_m", "mean_intensity", "contrast"});
    if (auto s = m.Optional("texture")) {
      if (auto v = r_.Enum<FloorTexture>(
              *s, {{"carpet", FloorTexture::kCarpet}, {"tile", FloorTexture::kTile}})) {
        floor.texture = *v;
      }
    }
    if (auto s = m.Optional("seed")) {
      if (auto v = r_.Seed(*s)) floor.seed = *v;
    }
    if (auto s = m.Optional("tile_size_m")) {
      if (auto v = r_.Number(*s, Length(kMaxFloorTileSize_m))) floor.tile_size_m = *v;
    }
    if (auto s = m.Optional("mean_intensity")) {
      if (auto v = r_.Number(*s, UnitInterval())) floor.mean_intensity = *v;
    }
    if (auto s = m.Optional("contrast")) {
      if (auto v = r_.Number(*s, UnitInterval())) floor.contrast = *v;
    }
  }

  void ReadWalls(const Field& f, WallSpec& walls) {
    const MapView m(r_, f, {"height_m", "thickness_m", "intensity"});
    if (auto s = m.Optional("height_m")) {
      if (auto v = r_.Number(*s, Length())) walls.height_m = *v;
    }
    if (auto s = m.Optional("thickness_m")) {
      marks_.wall_thickness = s;
      if (auto v = r_.Number(*s, Length())) walls.thickness_m = *v;
    }
    if (auto s = m.Optional("intensity")) {
      if (auto v = r_.Number(*s, UnitInterval())) walls.intensity = *v;
    }
  }

  void ReadLights(const Field& f, std::vector<LightSpec>& lights) {
    if (!f.node.IsSequence()) {
      r_.Report(f, "expected a list of lights, found " + Describe(f.node));
      return;
    }
    if (f.node.size() == 0) {
      r_.Report(f,
                "expected at least one light (leave 'lights' out for the default pair), "
                "found an empty list");
      return;
    }
    ReportBeyondCount(f, kMaxLights, "lights", "each is code in the renderer's shader");
    for (std::size_t i = 0; i < f.node.size(); ++i) {
      const YAML::Node item = f.node[i];
      lights.push_back(ReadLight({item, MarkOf(item), ItemPath(f.path, i)}));
    }
  }

  /// Reports a list longer than max_count at its first item past the limit.
  void ReportBeyondCount(const Field& list, int max_count, const std::string& what,
                         const std::string& why) {
    const auto max = static_cast<std::size_t>(max_count);
    if (list.node.size() <= max) return;
    const YAML::Node extra = list.node[max];
    r_.Report({extra, MarkOf(extra), ItemPath(list.path, max)},
              "expected at most " + std::to_string(max_count) + " " + what + " (" + why +
                  "), found " + std::to_string(list.node.size()));
  }

  LightSpec ReadLight(const Field& f) {
    LightSpec light;
    const std::vector<std::pair<std::string_view, LightType>> types = {
        {"ambient", LightType::kAmbient},
        {"directional", LightType::kDirectional},
        {"point", LightType::kPoint}};
    std::optional<LightType> type;
    if (const std::optional<std::string> text = ScalarEntry(f.node, "type")) {
      for (const auto& [name, value] : types) {
        if (*text == name) type = value;
      }
    }
    std::vector<std::string_view> known = {"type", "intensity"};
    std::vector<std::string_view> inapplicable = {"direction", "position_m"};
    std::string kind = "a light";
    if (type == LightType::kAmbient) kind = "an ambient light";
    if (type == LightType::kDirectional) {
      known.push_back("direction");
      inapplicable = {"position_m"};
      kind = "a directional light";
    }
    if (type == LightType::kPoint) {
      known.push_back("position_m");
      inapplicable = {"direction"};
      kind = "a point light";
    }
    if (!type) {
      known.insert(known.end(), inapplicable.begin(), inapplicable.end());
      inapplicable.clear();
    }
    const MapView m(r_, f, known, inapplicable, kind);
    if (auto s = m.Required("type", "ambient, directional or point")) {
      if (auto v = r_.Enum(*s, types)) light.type = *v;
    }
    if (auto s = m.Optional("intensity")) {
      if (auto v = r_.Number(*s, UnitInterval())) light.intensity = *v;
    }
    if (type == LightType::kDirectional) {
      if (auto s = m.Required("direction", "[x, y, z] in W, where the light goes")) {
        if (auto v = r_.Numbers(*s, 3, AnyNumber(""), "[x, y, z]")) {
          const Eigen::Vector3d dir = v->head<3>();
          if (!(dir.z() < 0.0)) {
            r_.Report(
                *s, "expected a direction going down (z < 0), found z = " + FormatNumber(dir.z()));
          } else {
            // Scaled first, so neither huge nor tiny components overflow or vanish when squared.
            light.direction_W = (dir / dir.cwiseAbs().maxCoeff()).normalized();
          }
        }
      }
    }
    if (type == LightType::kPoint) {
      if (auto s = m.Required("position_m", "[x, y, z] in W, metres")) {
        if (auto v = r_.Numbers(*s, 3, Coordinate(), "[x, y, z]")) {
          if (!((*v)[2] > 0.0)) {
            r_.Report(*s, "expected a light above the floor (z > 0 m), found z = " +
                              FormatNumber((*v)[2]));
          } else {
            light.position_W = v->head<3>();
          }
        }
      }
    }
    return light;
  }

  void ReadObstacles(const Field& f, std::vector<ObstacleSpec>& obstacles) {
    if (!f.node.IsSequence()) {
      r_.Report(f, "expected a list of obstacles, found " + Describe(f.node));
      return;
    }
    ReportBeyondCount(f, kMaxObstacles, "obstacles",
                      "each needs its own label in the 8-bit labels.png");
    for (std::size_t i = 0; i < f.node.size(); ++i) {
      const YAML::Node item = f.node[i];
      const Field item_field{item, MarkOf(item), ItemPath(f.path, i)};
      marks_.obstacle_position.emplace_back();
      marks_.obstacle_name.emplace_back();
      ObstacleSpec o;
      o.id = static_cast<int>(i) + 1;
      o.line = item_field.mark.line + 1;
      valid_.obstacle.push_back(Clean(d_, [&] { ReadObstacle(item_field, o); }));
      obstacles.push_back(std::move(o));
    }
  }

  void ReadObstacle(const Field& f, ObstacleSpec& o) {
    const std::vector<std::pair<std::string_view, ShapeType>> shapes = {
        {"box", ShapeType::kBox},
        {"cylinder", ShapeType::kCylinder},
        {"sphere", ShapeType::kSphere}};
    std::optional<ShapeType> shape;
    if (const std::optional<std::string> text = ScalarEntry(f.node, "shape")) {
      for (const auto& [name, value] : shapes) {
        if (*text == name) shape = value;
      }
    }
    std::vector<std::string_view> known = {"shape",           "name",         "position_m",
                                           "yaw_deg",         "intensity",    "pattern",
                                           "pattern_scale_m", "pattern_seed", "mass_kg"};
    std::vector<std::string_view> inapplicable;
    std::string kind;
    const std::vector<std::string_view> box_keys = {"size_m"};
    const std::vector<std::string_view> cylinder_keys = {"radius_m", "length_m", "lying"};
    if (shape == ShapeType::kBox) {
      known.insert(known.end(), box_keys.begin(), box_keys.end());
      inapplicable = cylinder_keys;
      kind = "a box";
    } else if (shape == ShapeType::kCylinder) {
      known.insert(known.end(), cylinder_keys.begin(), cylinder_keys.end());
      inapplicable = box_keys;
      kind = "a cylinder";
    } else if (shape == ShapeType::kSphere) {
      known.push_back("radius_m");
      inapplicable = {"size_m", "length_m", "lying"};
      kind = "a sphere";
    } else {
      known.insert(known.end(), box_keys.begin(), box_keys.end());
      known.insert(known.end(), cylinder_keys.begin(), cylinder_keys.end());
    }
    const MapView m(r_, f, known, inapplicable, kind);
    if (!m.ok()) return;
    if (auto s = m.Required("shape", "box, cylinder or sphere")) {
      if (auto v = r_.Enum(*s, shapes)) o.shape = *v;
    }
    if (auto s = m.Optional("name")) {
      marks_.obstacle_name.back() = s;
      if (auto v = r_.Text(*s)) o.name = *v;
    }
    if (auto s = m.Required("position_m", "[x, y] of the footprint's centre in W, metres")) {
      marks_.obstacle_position.back() = s;
      if (auto v = r_.Numbers(*s, 2, AnyNumber("metres"), "[x, y]")) o.position_W = v->head<2>();
    }
    if (auto s = m.Optional("yaw_deg")) {
      if (auto v = r_.Number(*s, AnyNumber("degrees"))) o.yaw_rad = *v * kRadPerDeg;
    }
    if (auto s = m.Optional("intensity")) {
      if (auto v = r_.Number(*s, UnitInterval())) o.intensity = *v;
    }
    if (auto s = m.Optional("pattern")) {
      if (auto v = r_.Enum<SurfacePattern>(*s, {{"uniform", SurfacePattern::kUniform},
                                                {"checker", SurfacePattern::kChecker},
                                                {"noise", SurfacePattern::kNoise}})) {
        o.pattern = *v;
      }
    }
    if (auto s = m.Optional("pattern_scale_m")) {
      if (auto v = r_.Number(*s, Length())) o.pattern_scale_m = *v;
    }
    if (auto s = m.Optional("pattern_seed")) {
      if (auto v = r_.Seed(*s)) o.pattern_seed = *v;
    }
    if (auto s = m.Optional("mass_kg")) {
      if (auto v = r_.Number(*s, Between(0.0, kMaxMass_kg, "kilograms; 0 = fixed"))) {
        if (*v > 0.0 && *v < kMinMass_kg) {
          r_.Report(*s, "expected 0 (fixed) or a mass in " +
                            FormatInterval(kMinMass_kg, kMaxMass_kg) + " kilograms, found " +
                            s->node.Scalar());
        } else {
          o.mass_kg = *v;
        }
      }
    }
    if (shape == ShapeType::kBox) {
      if (auto s = m.Required("size_m", "[x, y, z], the box's full extents in metres")) {
        if (auto v = r_.Numbers(*s, 3, Length(), "[x, y, z]")) o.size_m = v->head<3>();
      }
    }
    if (shape == ShapeType::kCylinder || shape == ShapeType::kSphere) {
      if (auto s = m.Required("radius_m", "a positive number, metres")) {
        if (auto v = r_.Number(*s, Length())) o.radius_m = *v;
      }
    }
    if (shape == ShapeType::kCylinder) {
      if (auto s = m.Required("length_m", "a positive number, metres")) {
        if (auto v = r_.Number(*s, Length())) o.length_m = *v;
      }
      if (auto s = m.Optional("lying")) {
        if (auto v = r_.Bool(*s)) o.lying = *v;
      }
    }
  }

  void ReadRobot(const Field& f, RobotSpec& robot) {
    const MapView m(r_, f, {"start", "radius_m", "height_m", "mass_kg", "limits"});
    if (auto s = m.Required("start", "a map {x_m, y_m, yaw_deg}, the start pose in W")) {
      marks_.start = s;
      valid_.start = Clean(d_, [&] { ReadStart(*s, robot.start); });
    }
    if (auto s = m.Optional("radius_m")) {
      valid_.robot_radius = Clean(d_, [&] {
        if (auto v = r_.Number(*s, Between(kMinRobotRadius_m, kMaxRobotRadius_m, "metres"))) {
          robot.radius_m = *v;
        }
      });
    } else {
      valid_.robot_radius = true;
    }
    if (auto s = m.Optional("height_m")) {
      if (auto v = r_.Number(*s, Length())) robot.height_m = *v;
    }
    if (auto s = m.Optional("mass_kg")) {
      if (auto v = r_.Number(*s, Between(kMinMass_kg, kMaxMass_kg, "kilograms"))) {
        robot.mass_kg = *v;
      }
    }
    if (auto s = m.Optional("limits")) ReadLimits(*s, robot.limits);
  }

  void ReadStart(const Field& f, Pose2& start) {
    const MapView m(r_, f, {"x_m", "y_m", "yaw_deg"});
    if (auto s = m.Required("x_m", "metres")) {
      if (auto v = r_.Number(*s, AnyNumber("metres"))) start.x_m = *v;
    }
    if (auto s = m.Required("y_m", "metres")) {
      if (auto v = r_.Number(*s, AnyNumber("metres"))) start.y_m = *v;
    }
    if (auto s = m.Optional("yaw_deg")) {
      if (auto v = r_.Number(*s, AnyNumber("degrees"))) start.yaw_rad = *v * kRadPerDeg;
    }
  }

  void ReadLimits(const Field& f, DriveLimits& limits) {
    const MapView m(r_, f,
                    {"max_translate_velocity_mps", "translate_acceleration_mps2",
                     "max_rotate_velocity_radps", "rotate_acceleration_radps2"});
    struct Entry {
      std::string_view key;
      double* value;
      double max;
      const char* unit;
    };
    const Entry entries[] = {{"max_translate_velocity_mps", &limits.max_translate_velocity_mps,
                              kMaxTranslateVelocity_mps, "m/s"},
                             {"translate_acceleration_mps2", &limits.translate_acceleration_mps2,
                              kMaxTranslateAcceleration_mps2, "m/s²"},
                             {"max_rotate_velocity_radps", &limits.max_rotate_velocity_radps,
                              kMaxRotateVelocity_radps, "rad/s"},
                             {"rotate_acceleration_radps2", &limits.rotate_acceleration_radps2,
                              kMaxRotateAcceleration_radps2, "rad/s²"}};
    for (const Entry& e : entries) {
      if (auto s = m.Optional(e.key)) {
        if (auto v = r_.Number(*s, PositiveAtMost(e.max, e.unit))) *e.value = *v;
      }
    }
  }

  void ReadCamera(const Field& f, CameraMountSpec& camera) {
    const MapView m(r_, f, {"model", "resolution", "height_m", "tilt_deg", "forward_m"});
    if (auto s = m.Optional("model")) {
      marks_.camera_model = s;
      if (auto v = r_.Text(*s)) camera.model = *v;
    }
    if (auto s = m.Optional("resolution")) {
      valid_.resolution = Clean(d_, [&] { ReadResolution(*s, camera); });
    } else {
      valid_.resolution = true;
    }
    if (auto s = m.Optional("height_m")) {
      if (auto v = r_.Number(
              *s, Between(kMinLength_m, kMaxLength_m, "metres, optical centre above the floor"))) {
        camera.height_m = *v;
      }
    }
    if (auto s = m.Optional("tilt_deg")) {
      const NumberRule tilt{"a number in (0, 90)", "degrees down from horizontal", 0.0, 90.0};
      if (auto v = r_.Number(*s, tilt)) camera.tilt_rad = *v * kRadPerDeg;
    }
    if (auto s = m.Optional("forward_m")) {
      marks_.camera_forward = s;
      if (auto v = r_.Number(*s, AnyNumber("metres"))) camera.forward_m = *v;
    }
  }

  void ReadResolution(const Field& f, CameraMountSpec& camera) {
    const NumberRule pixels{"a positive integer", "pixels", 0.0};
    const auto v = r_.Numbers(f, 2, pixels, "[width, height]");
    if (!v) return;
    const double w = (*v)[0];
    const double h = (*v)[1];
    for (const Resolution& supported : kSupportedResolutions) {
      if (w == supported.width_px && h == supported.height_px) {
        camera.width_px = supported.width_px;
        camera.height_px = supported.height_px;
        return;
      }
    }
    r_.Report(f, "expected a supported resolution (" + SupportedResolutionsText() + "), found " +
                     FormatNumber(w) + "x" + FormatNumber(h));
  }

  void ReadGoal(const Field& f, Eigen::Vector2d& goal_W) {
    const MapView m(r_, f, {"x_m", "y_m"});
    if (auto s = m.Required("x_m", "metres")) {
      if (auto v = r_.Number(*s, AnyNumber("metres"))) goal_W.x() = *v;
    }
    if (auto s = m.Required("y_m", "metres")) {
      if (auto v = r_.Number(*s, AnyNumber("metres"))) goal_W.y() = *v;
    }
  }

  void ReadNoise(const Field& f, NoiseSpec& noise) {
    const MapView m(r_, f, {"seed", "image_sigma", "odometry"});
    if (auto s = m.Optional("seed")) {
      if (auto v = r_.Seed(*s)) noise.seed = *v;
    }
    if (auto s = m.Optional("image_sigma")) {
      if (auto v = r_.Number(*s, Between(0.0, kMaxImageSigma, "grey levels"))) {
        noise.image_sigma = *v;
      }
    }
    if (auto s = m.Optional("odometry")) {
      const MapView o(r_, *s, {"translation_sigma_m", "rotation_sigma_rad"});
      if (auto t = o.Optional("translation_sigma_m")) {
        if (auto v = r_.Number(*t, Between(0.0, kMaxOdometrySigma, "metres per √metre driven"))) {
          noise.odometry.translation_sigma_m = *v;
        }
      }
      if (auto t = o.Optional("rotation_sigma_rad")) {
        if (auto v = r_.Number(*t, Between(0.0, kMaxOdometrySigma, "radians per √radian turned"))) {
          noise.odometry.rotation_sigma_rad = *v;
        }
      }
    }
  }

  void ReadExpectations(const Field& f, Expectations& expect) {
    constexpr long long kMaxCount = std::numeric_limits<int>::max();
    const MapView m(r_, f, {"goal_reachable", "goal_radius_m", "max_collisions", "max_cycles"});
    if (auto s = m.Optional("goal_reachable")) {
      if (auto v = r_.Bool(*s)) expect.goal_reachable = *v;
    }
    if (auto s = m.Optional("goal_radius_m")) {
      if (auto v = r_.Number(*s, PositiveAtMost(kMaxLength_m, "metres"))) {
        expect.goal_radius_m = *v;
      }
    }
    if (auto s = m.Optional("max_collisions")) {
      if (auto v = r_.Integer(*s, 0, kMaxCount, "an integer ≥ 0")) {
        expect.max_collisions = static_cast<int>(*v);
      }
    }
    if (auto s = m.Optional("max_cycles")) {
      if (auto v = r_.Integer(*s, 1, kMaxCycles,
                              "an integer in [1, " + std::to_string(kMaxCycles) + "]")) {
        expect.max_cycles = static_cast<int>(*v);
      }
    }
  }

  void CheckCamera(const Scene& scene) {
    if (marks_.camera_model && valid_.resolution) {
      try {
        nav::PinholeCamera::FromModelName(scene.camera.model, scene.camera.width_px,
                                          scene.camera.height_px);
      } catch (const std::invalid_argument& e) {
        r_.Report(*marks_.camera_model, e.what());
      }
    }
    if (marks_.camera_forward && valid_.robot_radius &&
        std::abs(scene.camera.forward_m) > scene.robot.radius_m) {
      r_.Report(*marks_.camera_forward,
                "expected the camera on the top plate, |forward_m| ≤ robot.radius_m = " +
                    FormatNumber(scene.robot.radius_m) + " m, found " +
                    FormatNumber(scene.camera.forward_m));
    }
  }

  /// The obstacle's label in messages: "obstacles[2] ('crate', line 14)".
  static std::string Label(const ObstacleSpec& o) {
    return "obstacles[" + std::to_string(o.id - 1) + "] (" +
           (o.name.empty() ? "" : "'" + o.name + "', ") + "line " + std::to_string(o.line) + ")";
  }

  void CheckGeometry(const Scene& scene) {
    CheckObstacleNames(scene);
    if (!valid_.room_size) return;
    const RoomSpec& room = scene.room;
    if (room.walls && valid_.walls && marks_.wall_thickness) {
      const double half_min_m = 0.5 * std::min(room.size_x_m, room.size_y_m);
      if (room.walls->thickness_m >= half_min_m) {
        r_.Report(*marks_.wall_thickness,
                  "expected walls thinner than half the room's shorter side (" +
                      FormatNumber(half_min_m) + " m), found " +
                      FormatNumber(room.walls->thickness_m));
        return;
      }
    }
    if (room.walls && !valid_.walls) return;
    const AlignedBox2 interior = RoomInterior_W(room);
    const AlignedBox2 slack_interior{interior.min_W.array() - kGeometrySlack_m,
                                     interior.max_W.array() + kGeometrySlack_m};
    const std::string floor_words =
        std::string(room.walls ? "the free floor inside the walls, " : "the room, ") +
        FormatBox(interior);

    for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
      if (!valid_.obstacle[i] || !marks_.obstacle_position[i]) continue;
      const AlignedBox2 bounds = FootprintBounds_W(scene.obstacles[i]);
      if (!slack_interior.Contains(bounds)) {
        r_.Report(*marks_.obstacle_position[i], "expected the footprint inside " + floor_words +
                                                    ", found it spanning " + FormatBox(bounds));
      }
    }

    if (valid_.goal && marks_.goal) {
      if (!slack_interior.Contains(scene.goal_W)) {
        r_.Report(*marks_.goal, "expected the goal inside " + floor_words + ", found " +
                                    FormatPoint(scene.goal_W));
      }
      for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
        if (!valid_.obstacle[i]) continue;
        if (FootprintSignedDistance_m(scene.obstacles[i], scene.goal_W) < 0.0) {
          r_.Report(*marks_.goal, "expected the goal on free floor, found " +
                                      FormatPoint(scene.goal_W) + " inside " +
                                      Label(scene.obstacles[i]));
        }
      }
    }

    if (valid_.start && valid_.robot_radius && marks_.start) {
      const Eigen::Vector2d start_W(scene.robot.start.x_m, scene.robot.start.y_m);
      const double r_m = scene.robot.radius_m;
      const AlignedBox2 disc{start_W.array() - r_m, start_W.array() + r_m};
      if (!slack_interior.Contains(disc)) {
        r_.Report(*marks_.start, "expected the robot (radius " + FormatNumber(r_m) + " m) inside " +
                                     floor_words + ", found it at " + FormatPoint(start_W));
      }
      for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
        if (!valid_.obstacle[i]) continue;
        const double clearance_m = FootprintSignedDistance_m(scene.obstacles[i], start_W) - r_m;
        if (clearance_m < 0.0) {
          r_.Report(*marks_.start, "expected the robot (radius " + FormatNumber(r_m) + " m) at " +
                                       FormatPoint(start_W) + " clear of " +
                                       Label(scene.obstacles[i]) + ", found them overlapping by " +
                                       FormatNumber(-clearance_m) + " m");
        }
      }
    }
  }

  void CheckObstacleNames(const Scene& scene) {
    for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
      const std::string& name = scene.obstacles[i].name;
      if (name.empty() || !marks_.obstacle_name[i]) continue;
      for (std::size_t j = 0; j < i; ++j) {
        if (scene.obstacles[j].name == name) {
          r_.Report(*marks_.obstacle_name[i], "expected a unique obstacle name, found '" + name +
                                                  "' also used by " + Label(scene.obstacles[j]));
          break;
        }
      }
    }
  }

  Diagnostics& d_;
  Reader r_;
  Marks marks_;
  Validity valid_;
};

}  // namespace

bool IsSupportedResolution(int width_px, int height_px) {
  return std::any_of(
      std::begin(kSupportedResolutions), std::end(kSupportedResolutions),
      [&](const Resolution& r) { return r.width_px == width_px && r.height_px == height_px; });
}

std::string SupportedResolutionsText() {
  std::string text;
  for (const Resolution& r : kSupportedResolutions) {
    text +=
        (text.empty() ? "" : ", ") + std::to_string(r.width_px) + "x" + std::to_string(r.height_px);
  }
  return text;
}

namespace {

// The one YAML document of `yaml_text`; syntax errors, an empty text (`empty_message`) and more
// than one document reported through `diagnostics` (throwing for the first two).
YAML::Node LoadDocument(const std::string& yaml_text, Diagnostics& diagnostics,
                        const std::string& empty_message) {
  YAML::Node root;
  std::vector<YAML::Mark> starts;
  try {
    const DocumentScan scan = ScanDocuments(yaml_text);
    if (scan.stalled) {
      const auto at = static_cast<std::size_t>(std::max(scan.stalled->pos, 0));
      const char c = at < yaml_text.size() ? yaml_text[at] : ' ';
      diagnostics.Report(
          *scan.stalled, "",
          std::string("YAML syntax error: no node can begin with ") +
              (std::isprint(static_cast<unsigned char>(c)) != 0 ? "'" + std::string(1, c) + "'"
                                                                : "this character"));
      diagnostics.Throw();
    }
    starts = scan.starts;
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    diagnostics.Report(e.mark, "", "YAML syntax error: " + e.msg);
    diagnostics.Throw();
  } catch (const YAML::Exception& e) {
    diagnostics.Report(e.mark, "", "YAML error: " + e.msg);
    diagnostics.Throw();
  }
  if (starts.empty() || root.IsNull()) {
    diagnostics.Report(YAML::Mark(), "", empty_message);
    diagnostics.Throw();
  }
  if (starts.size() > 1) {
    diagnostics.Report(starts[1], "",
                       "expected one YAML document, found " + std::to_string(starts.size()));
  }
  return root;
}

}  // namespace

Scene ParseScene(const std::string& yaml_text, const std::string& source_name) {
  Diagnostics diagnostics(source_name);
  const YAML::Node root = LoadDocument(yaml_text, diagnostics,
                                       "the scene is empty; expected a map with at least the keys "
                                       "name, room, robot and goal");
  SceneReader reader(diagnostics, yaml_text);
  Scene scene = reader.Read({root, MarkOf(root), ""});
  if (diagnostics.count() > 0) diagnostics.Throw();
  return scene;
}

CameraMountSpec ParseCameraBlock(const std::string& yaml_text, const std::string& source_name) {
  Diagnostics diagnostics(source_name);
  const YAML::Node root =
      LoadDocument(yaml_text, diagnostics, "the file is empty; expected a map with a camera block");
  SceneReader reader(diagnostics, yaml_text);
  const CameraMountSpec camera = reader.ReadCameraFile({root, MarkOf(root), ""});
  if (diagnostics.count() > 0) diagnostics.Throw();
  return camera;
}

}  // namespace fbn::sim
