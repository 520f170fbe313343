#pragma once
/// @file
/// The RWI B12 base's serial command language: framing of commands, and parsing of what the
/// base sends back (docs/b12.md).
///
/// Host → base: a two-letter mnemonic, optionally a space and an upper-case hexadecimal
/// argument (no "0x", no padding), then CR — e.g. "TV 600\r", "TH\r". The argument is masked to
/// the mnemonic's width (8, 16 or 32 bits) and a value that does not fit is refused.
/// Base → host: lines ended by CR and/or LF. A line may start with the prompt '*'. Lines
/// starting with '%' are messages the base sends on its own ("%WDT motors stopped"). Query
/// replies and status-report items are a tag, a space and a hexadecimal value ("TW 00001234",
/// "BBS FFFF"). Nothing here does I/O: these are pure functions and small state machines, so a
/// fuzzer can drive them.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace fbn::robot::b12 {

/// Width in bits of a mnemonic's argument: 0 when it takes none, nullopt for an unknown
/// mnemonic.
std::optional<int> ArgumentBits(std::string_view mnemonic);

/// "MN\r" for a mnemonic without an argument. Aborts (a programming error) for an unknown one or
/// one that needs an argument.
std::string FormatCommand(std::string_view mnemonic);

/// "MN HEX\r". Returns nullopt if the value does not fit the mnemonic's width (the command is
/// refused, not truncated). Aborts for an unknown mnemonic or one that takes no argument.
std::optional<std::string> FormatCommand(std::string_view mnemonic, std::uint32_t value);

/// Splits the byte stream from the base into lines at CR or LF (CR LF counts once; empty lines
/// are dropped). A line longer than kMaxLineLength is cut there and flagged as overflowed.
class LineSplitter {
 public:
  static constexpr std::size_t kMaxLineLength = 128;

  struct Line {
    std::string text;
    bool overflowed = false;
  };

  void Feed(std::string_view bytes);
  /// The next complete line, in order; nullopt when none is complete.
  std::optional<Line> Next();
  /// Bytes held that do not yet end a line.
  std::size_t pending() const { return partial_.size(); }
  void Clear();

 private:
  std::string partial_;
  bool partial_overflowed_ = false;
  std::deque<Line> ready_;
};

/// The prompt alone ("*").
struct Prompt {};
/// A message of the base's own ("%WDT motors stopped"), without the '%'.
struct BaseMessage {
  std::string text;
};
/// "TAG HEX": a query reply (TW, RW, BV, BC, CL, BS, …) or a status-report item (CLK, BBS, BPX,
/// BPY, TPH, TVE, TSF, RVE, RSF).
struct TaggedValue {
  std::string tag;
  std::uint32_t value = 0;
};
/// Anything else: an echo, garbage, a line cut short.
struct Unparsed {
  std::string text;
};

using Reply = std::variant<Prompt, BaseMessage, TaggedValue, Unparsed>;

/// Parses one line (without its terminator). A leading '*' is dropped first; what is left
/// decides. Never throws; anything it cannot read is Unparsed.
Reply ParseLine(std::string_view line);

/// True for the tags of the periodic status report.
bool IsReportTag(std::string_view tag);

/// The status report items BeeSoft asks for with SD 0xA0A7A, in the base's fixed order.
struct StatusReport {
  std::optional<std::uint32_t> clock;    ///< CLK, 1/256 s
  std::optional<std::uint16_t> bumps;    ///< BBS, 0xFFFF = none pressed
  std::optional<std::uint16_t> x;        ///< BPX, offset 32768, 256 encoder counts a unit
  std::optional<std::uint16_t> y;        ///< BPY
  std::optional<std::uint16_t> heading;  ///< TPH, top-plate heading, rotate counts
  std::optional<std::uint16_t> translate_velocity;  ///< TVE
  std::optional<std::uint16_t> translate_status;    ///< TSF, bit 0x100 = negative direction
  std::optional<std::uint16_t> rotate_velocity;     ///< RVE
  std::optional<std::uint16_t> rotate_status;       ///< RSF
};

/// Collects report items into a StatusReport. A report starts with CLK (the driver asks for
/// SD A0A7A) and RSF ends it. An item out of order, a repeated one, or a value wider than 16 bits
/// (32 for CLK) discards the report in progress, which counts as rejected; items that arrive
/// before the next CLK are ignored.
class ReportAssembler {
 public:
  /// Feeds one item; returns the finished report when this item ends it.
  std::optional<StatusReport> Add(const TaggedValue& item);
  int rejected() const { return rejected_; }

 private:
  StatusReport current_;
  int next_index_ = 0;
  bool started_ = false;
  int rejected_ = 0;
};

}  // namespace fbn::robot::b12
