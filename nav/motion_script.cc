#include "nav/motion_script.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace fbn::nav {
namespace {

constexpr double kMetresPerCentimetre = 0.01;
constexpr double kMetresPerMillimetre = 0.001;
constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/// A word of a step and where it starts in the script (0-based offset).
struct Token {
  std::string_view text;
  std::size_t offset = 0;
};

std::vector<Token> Tokenize(std::string_view script, std::size_t begin, std::size_t end) {
  std::vector<Token> tokens;
  std::size_t i = begin;
  while (i < end) {
    while (i < end && IsSpace(script[i])) ++i;
    if (i == end) break;
    const std::size_t start = i;
    while (i < end && !IsSpace(script[i])) ++i;
    tokens.push_back({script.substr(start, i - start), start});
  }
  return tokens;
}

struct Unit {
  std::string_view name;
  double factor;
};

/// Parses one step from its tokens. step_text is the trimmed step for messages.
class StepParser {
 public:
  StepParser(int step_number, std::string_view step_text, std::vector<Token> tokens)
      : step_number_(step_number), step_text_(step_text), tokens_(std::move(tokens)) {}

  MotionStep Parse() {
    const Token& keyword = tokens_.front();
    if (keyword.text == "halt") {
      if (tokens_.size() > 1) Fail(tokens_[1], Expected("nothing after 'halt'", tokens_[1]));
      return {MotionKind::kHalt, 0.0};
    }
    if (keyword.text == "translate") {
      static constexpr Unit kUnits[] = {
          {"m", 1.0}, {"cm", kMetresPerCentimetre}, {"mm", kMetresPerMillimetre}};
      return Checked({MotionKind::kTranslate,
                      ParseQuantity("a distance", kUnits, "a length unit, m, cm or mm", "")});
    }
    if (keyword.text == "rotate") {
      static constexpr Unit kUnits[] = {{"deg", kRadiansPerDegree}, {"rad", 1.0}};
      return Checked(
          {MotionKind::kRotate, ParseQuantity("an angle", kUnits, "an angle unit, deg or rad",
                                              "rotation needs a unit, deg or rad")});
    }
    if (keyword.text == "wait") {
      static constexpr Unit kUnits[] = {{"s", 1.0}};
      const double duration_s = ParseQuantity("a duration", kUnits, "a time unit, s", "");
      if (duration_s < 0.0) Fail(tokens_[1], Expected("a duration of at least 0 s", tokens_[1]));
      return Checked({MotionKind::kWait, duration_s});
    }
    Fail(keyword, Expected("translate, rotate, wait or halt", keyword));
  }

 private:
  /// The step, or an error at its number when it is beyond the limits.
  MotionStep Checked(const MotionStep& step) const {
    const std::string problem = MotionStepProblem(step);
    if (!problem.empty()) Fail(tokens_[1], "expected " + problem);
    return step;
  }

  static std::string Expected(std::string_view what, const Token& found) {
    return "expected " + std::string(what) + ", found '" + std::string(found.text) + "'";
  }

  /// The value after the keyword: a number and a unit, touching it or as the next word.
  /// missing_unit is the message when a unit is required and absent (empty: the unit is
  /// optional and the bare number is already in the base unit).
  template <std::size_t N>
  double ParseQuantity(std::string_view what, const Unit (&units)[N],
                       std::string_view unit_expected, std::string_view missing_unit) {
    const Token& keyword = tokens_.front();
    if (tokens_.size() < 2) {
      Fail(Token{"", keyword.offset},
           "expected " + std::string(what) + " after '" + std::string(keyword.text) + "'");
    }
    const Token& number = tokens_[1];
    std::string_view digits = number.text;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    const bool plausible =
        !digits.empty() &&
        (std::isdigit(static_cast<unsigned char>(digits.front())) != 0 || digits.front() == '.' ||
         (digits.front() == '-' && digits.data() == number.text.data()));
    double value = 0.0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (!plausible || error != std::errc()) {
      Fail(number, Expected(std::string(what) + " as a number", number));
    }
    if (!std::isfinite(value))
      Fail(number, Expected(std::string(what) + " as a finite number", number));

    std::string_view unit_text(end, static_cast<std::size_t>(digits.data() + digits.size() - end));
    Token unit_token{unit_text, number.offset + number.text.size() - unit_text.size()};
    std::size_t used = 2;
    if (unit_text.empty() && tokens_.size() > 2) {
      unit_token = tokens_[2];
      unit_text = unit_token.text;
      used = 3;
    }
    if (unit_text.empty()) {
      if (!missing_unit.empty()) Fail(number, std::string(missing_unit));
      return value;
    }
    const Unit* unit = nullptr;
    for (const Unit& candidate : units) {
      if (candidate.name == unit_text) unit = &candidate;
    }
    if (unit == nullptr) Fail(unit_token, Expected(unit_expected, unit_token));
    if (tokens_.size() > used) {
      Fail(tokens_[used], Expected("the end of the step", tokens_[used]));
    }
    return value * unit->factor;
  }

  [[noreturn]] void Fail(const Token& at, const std::string& message) const {
    throw MotionScriptError(step_number_, static_cast<int>(at.offset) + 1, std::string(step_text_),
                            message);
  }

  int step_number_;
  std::string_view step_text_;
  std::vector<Token> tokens_;
};

std::string FormatNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

std::string_view Trim(std::string_view text) {
  while (!text.empty() && IsSpace(text.front())) text.remove_prefix(1);
  while (!text.empty() && IsSpace(text.back())) text.remove_suffix(1);
  return text;
}

}  // namespace

std::string MotionStepProblem(const MotionStep& step) {
  const double v = step.value;
  switch (step.kind) {
    case MotionKind::kTranslate:
      if (std::isfinite(v) && std::abs(v) <= kMaxTranslate_m) return "";
      return "a distance of at most " + FormatNumber(kMaxTranslate_m) + " m either way, found " +
             FormatNumber(v) + " m";
    case MotionKind::kRotate:
      if (std::isfinite(v) && std::abs(v) <= kMaxRotate_rad) return "";
      return "an angle of at most " + FormatNumber(kMaxRotate_rad / kRadiansPerDegree) +
             " deg (ten turns) either way, found " + FormatNumber(v / kRadiansPerDegree) + " deg";
    case MotionKind::kWait:
      if (v >= 0.0 && v <= kMaxWait_s) return "";
      return "a duration in [0, " + FormatNumber(kMaxWait_s) + "] s, found " + FormatNumber(v) +
             " s";
    case MotionKind::kHalt:
      return "";
  }
  return "a known kind of step";
}

MotionScriptError::MotionScriptError(int step_number, int column, std::string step_text,
                                     std::string message)
    : std::runtime_error("motion step " + std::to_string(step_number) + " (column " +
                         std::to_string(column) + "): '" + step_text + "': " + message),
      step_number_(step_number),
      column_(column),
      step_text_(std::move(step_text)) {}

std::vector<MotionStep> ParseMotionScript(std::string_view script) {
  std::vector<MotionStep> steps;
  std::size_t begin = 0;
  int step_number = 0;
  while (begin <= script.size()) {
    std::size_t end = script.find(';', begin);
    const bool last = end == std::string_view::npos;
    if (last) end = script.size();
    ++step_number;
    std::vector<Token> tokens = Tokenize(script, begin, end);
    if (tokens.empty()) {
      // One trailing ';' may end a non-empty script.
      if (last && !steps.empty() && begin > 0) break;
      const std::string expected = steps.empty() && last && step_number == 1
                                       ? "expected at least one step, the script is empty"
                                       : "expected a step between ';' separators, found nothing";
      throw MotionScriptError(step_number, static_cast<int>(begin) + 1, "", expected);
    }
    const std::string_view text = Trim(script.substr(begin, end - begin));
    steps.push_back(StepParser(step_number, text, std::move(tokens)).Parse());
    if (last) break;
    begin = end + 1;
  }
  return steps;
}

}  // namespace fbn::nav
