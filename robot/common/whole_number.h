#pragma once
/// @file
/// Whole numbers from command-line text, without the wrap-around of stream or CLI11 parsing
/// ("-1" or "18446744073709551616" as a std::uint64_t).

#include <charconv>
#include <optional>
#include <string_view>
#include <system_error>

namespace fbn::robot {

/// The value of `text` when all of it is a whole number of type T in T's range: decimal digits,
/// a leading '-' only for signed T; no '+', no spaces, no fraction or exponent. nullopt
/// otherwise (empty, out of range, trailing characters).
template <typename T>
std::optional<T> ParseWholeNumber(std::string_view text) {
  T value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

}  // namespace fbn::robot
