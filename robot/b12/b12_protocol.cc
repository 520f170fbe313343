#include "robot/b12/b12_protocol.h"

#include <array>
#include <cctype>
#include <cstdio>
#include <cstdlib>

namespace fbn::robot::b12 {
namespace {

struct MnemonicWidth {
  std::string_view mnemonic;
  int bits;
};

// The B12 help screen's argument widths (0: no argument); the rotate group mirrors translate.
constexpr std::array<MnemonicWidth, 58> kMnemonics = {{
    {"KI", 0},  {"VR", 0},  {"SH", 0},  {"FD", 0}, {"HD", 0},  {"SR", 32}, {"SD", 32}, {"SP", 16},
    {"ED", 0},  {"EA", 0},  {"WD", 16}, {"CL", 0}, {"LP", 32}, {"LH", 16}, {"IX", 0},  {"BE", 16},
    {"BS", 0},  {"BV", 0},  {"BC", 0},  {"JD", 8}, {"RD", 8},  {"DL", 32}, {"WE", 8},  {"UM", 8},
    {"TV", 16}, {"TA", 16}, {"TH", 0},  {"TL", 0}, {"T>", 32}, {"T<", 32}, {"T+", 0},  {"T-", 0},
    {"TT", 8},  {"TS", 16}, {"TF", 8},  {"TZ", 8}, {"TR", 16}, {"TP", 32}, {"TW", 0},  {"TC", 0},
    {"RV", 16}, {"RA", 16}, {"RH", 0},  {"RL", 0}, {"R>", 32}, {"R<", 32}, {"R+", 0},  {"R-", 0},
    {"RT", 8},  {"RS", 16}, {"RF", 8},  {"RZ", 8}, {"RR", 16}, {"RP", 32}, {"RW", 0},  {"RC", 0},
    {"IM", 16}, {"DM", 0},
}};

// The periodic status report's items in the base's fixed order (SD 0xA0A7A).
constexpr std::array<std::string_view, 9> kReportTags = {"CLK", "BBS", "BPX", "BPY", "TPH",
                                                         "TVE", "TSF", "RVE", "RSF"};

[[noreturn]] void Die(const char* what, std::string_view mnemonic) {
  std::fprintf(stderr, "b12::FormatCommand: %s '%.*s'\n", what, static_cast<int>(mnemonic.size()),
               mnemonic.data());
  std::abort();
}

bool IsHexDigit(char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; }

/// Parses 1–8 hex digits; nullopt for anything else.
std::optional<std::uint32_t> ParseHex(std::string_view text) {
  if (text.empty() || text.size() > 8) return std::nullopt;
  std::uint32_t value = 0;
  for (char c : text) {
    if (!IsHexDigit(c)) return std::nullopt;
    const int digit = std::isdigit(static_cast<unsigned char>(c))
                          ? c - '0'
                          : std::tolower(static_cast<unsigned char>(c)) - 'a' + 10;
    value = (value << 4) | static_cast<std::uint32_t>(digit);
  }
  return value;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::optional<int> ArgumentBits(std::string_view mnemonic) {
  for (const MnemonicWidth& m : kMnemonics) {
    if (m.mnemonic == mnemonic) return m.bits;
  }
  return std::nullopt;
}

std::string FormatCommand(std::string_view mnemonic) {
  const std::optional<int> bits = ArgumentBits(mnemonic);
  if (!bits) Die("unknown mnemonic", mnemonic);
  if (*bits != 0) Die("argument missing for", mnemonic);
  return std::string(mnemonic) + "\r";
}

std::optional<std::string> FormatCommand(std::string_view mnemonic, std::uint32_t value) {
  const std::optional<int> bits = ArgumentBits(mnemonic);
  if (!bits) Die("unknown mnemonic", mnemonic);
  if (*bits == 0) Die("no argument is taken by", mnemonic);
  if (*bits < 32 && (value >> *bits) != 0) return std::nullopt;
  char hex[16];
  std::snprintf(hex, sizeof hex, "%X", static_cast<unsigned>(value));
  return std::string(mnemonic) + " " + hex + "\r";
}

void LineSplitter::Feed(std::string_view bytes) {
  for (char c : bytes) {
    if (c == '\r' || c == '\n') {
      if (!partial_.empty() || partial_overflowed_) {
        ready_.push_back({partial_, partial_overflowed_});
      }
      partial_.clear();
      partial_overflowed_ = false;
    } else if (partial_.size() < kMaxLineLength) {
      partial_.push_back(c);
    } else {
      partial_overflowed_ = true;
    }
  }
}

std::optional<LineSplitter::Line> LineSplitter::Next() {
  if (ready_.empty()) return std::nullopt;
  Line line = std::move(ready_.front());
  ready_.pop_front();
  return line;
}

void LineSplitter::Clear() {
  partial_.clear();
  partial_overflowed_ = false;
  ready_.clear();
}

Reply ParseLine(std::string_view line) {
  std::string_view s = Trim(line);
  if (!s.empty() && s.front() == '*') s = Trim(s.substr(1));
  if (s.empty()) return Prompt{};
  if (s.front() == '%') return BaseMessage{std::string(Trim(s.substr(1)))};
  const std::string_view::size_type space = s.find(' ');
  if (space != std::string_view::npos && space >= 2 && space <= 3) {
    const std::string_view tag = s.substr(0, space);
    bool tag_ok = true;
    for (char c : tag) {
      tag_ok = tag_ok && std::isupper(static_cast<unsigned char>(c)) != 0;
    }
    if (tag_ok) {
      if (const std::optional<std::uint32_t> value = ParseHex(Trim(s.substr(space + 1)))) {
        return TaggedValue{std::string(tag), *value};
      }
    }
  }
  return Unparsed{std::string(s)};
}

bool IsReportTag(std::string_view tag) {
  for (std::string_view t : kReportTags) {
    if (t == tag) return true;
  }
  return false;
}

std::optional<StatusReport> ReportAssembler::Add(const TaggedValue& item) {
  int index = -1;
  for (int i = 0; i < static_cast<int>(kReportTags.size()); ++i) {
    if (kReportTags[static_cast<std::size_t>(i)] == item.tag) index = i;
  }
  if (index < 0) return std::nullopt;
  const bool too_wide = index != 0 && item.value > 0xFFFF;  // only CLK is 32 bits
  if (too_wide || (started_ && index < next_index_)) {
    // A bad item, or a new report beginning before the last one ended (bytes were lost): the
    // report in progress is discarded.
    if (started_) ++rejected_;
    current_ = {};
    started_ = false;
    next_index_ = 0;
    if (too_wide) return std::nullopt;
  }
  if (!started_ && index != 0) return std::nullopt;  // the tail of a report already discarded
  started_ = true;
  next_index_ = index + 1;
  const auto v16 = static_cast<std::uint16_t>(item.value);
  switch (index) {
    case 0:
      current_.clock = item.value;
      break;
    case 1:
      current_.bumps = v16;
      break;
    case 2:
      current_.x = v16;
      break;
    case 3:
      current_.y = v16;
      break;
    case 4:
      current_.heading = v16;
      break;
    case 5:
      current_.translate_velocity = v16;
      break;
    case 6:
      current_.translate_status = v16;
      break;
    case 7:
      current_.rotate_velocity = v16;
      break;
    default:
      current_.rotate_status = v16;
      break;
  }
  if (index + 1 < static_cast<int>(kReportTags.size())) return std::nullopt;
  StatusReport done = current_;
  current_ = {};
  started_ = false;
  next_index_ = 0;
  return done;
}

}  // namespace fbn::robot::b12
