// libFuzzer target: the B12 reply and status-report parser (robot/b12/b12_protocol.h) fed arbitrary
// bytes from the serial line, in arbitrary chunks. Checks its invariants, not only for crashes:
// lines never hold a terminator and never exceed the limit; a parsed value reprints and reparses
// to itself; the assembler only ever emits whole reports. Run: scripts/fuzz.sh (docs/b12.md).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "robot/b12/b12_protocol.h"

namespace {

void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant broken: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace fbn::robot::b12;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  LineSplitter splitter;
  ReportAssembler assembler;
  // The first byte, if any, chooses the chunk size the rest arrives in.
  const std::size_t chunk = size == 0 ? 1 : 1 + data[0] % 17;
  for (std::size_t at = size == 0 ? 0 : 1; at < size; at += chunk) {
    splitter.Feed(bytes.substr(at, chunk));
    while (const auto line = splitter.Next()) {
      Check(line->text.find_first_of("\r\n") == std::string::npos, "terminator inside a line");
      Check(line->text.size() <= LineSplitter::kMaxLineLength, "line longer than the limit");
      const Reply reply = ParseLine(line->text);
      if (const auto* tagged = std::get_if<TaggedValue>(&reply)) {
        Check(tagged->tag.size() >= 2 && tagged->tag.size() <= 3, "tag length");
        char hex[16];
        std::snprintf(hex, sizeof hex, "%X", static_cast<unsigned>(tagged->value));
        const Reply again = ParseLine(tagged->tag + " " + hex);
        const auto* back = std::get_if<TaggedValue>(&again);
        Check(back != nullptr && back->tag == tagged->tag && back->value == tagged->value,
              "a tagged value does not round-trip");
        if (const auto report = assembler.Add(*tagged)) {
          Check(report->clock.has_value() && report->rotate_status.has_value(),
                "a report without its first or last item");
        }
      }
    }
  }
  Check(splitter.pending() <= LineSplitter::kMaxLineLength, "pending bytes beyond the limit");
  return 0;
}
