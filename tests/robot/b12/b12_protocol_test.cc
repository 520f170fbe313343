#include "robot/b12/b12_protocol.h"

#include <gtest/gtest.h>

namespace fbn::robot::b12 {
namespace {

TEST(B12Protocol, FormatsCommandsAsTheBaseExpects) {
  EXPECT_EQ(FormatCommand("HD"), "HD\r");
  EXPECT_EQ(FormatCommand("TH"), "TH\r");
  EXPECT_EQ(FormatCommand("TV", 0x600), "TV 600\r");
  EXPECT_EQ(FormatCommand("R>", 0x100), "R> 100\r");
  EXPECT_EQ(FormatCommand("SD", 0xA0A7A), "SD A0A7A\r");
  EXPECT_EQ(FormatCommand("T>", 0xFFFFFFFFu), "T> FFFFFFFF\r");
  EXPECT_EQ(FormatCommand("WD", 0), "WD 0\r");
}

TEST(B12Protocol, RefusesArgumentsWiderThanTheMnemonic) {
  EXPECT_EQ(FormatCommand("TV", 0x10000), std::nullopt);  // 16 bits
  EXPECT_EQ(FormatCommand("JD", 0x100), std::nullopt);    // 8 bits
  EXPECT_TRUE(FormatCommand("JD", 0xFF).has_value());
  EXPECT_EQ(ArgumentBits("TW"), 0);
  EXPECT_EQ(ArgumentBits("T<"), 32);
  EXPECT_EQ(ArgumentBits("ZZ"), std::nullopt);
}

TEST(B12ProtocolDeathTest, UnknownMnemonicsAreProgrammingErrors) {
  EXPECT_DEATH(FormatCommand("ZZ"), "unknown mnemonic");
  EXPECT_DEATH(FormatCommand("TV"), "argument missing");
  EXPECT_DEATH(FormatCommand("TH", 1), "no argument");
}

TEST(B12Protocol, SplitsLinesAtCrOrLfAcrossFeeds) {
  LineSplitter splitter;
  splitter.Feed("*TW 00");
  EXPECT_EQ(splitter.Next(), std::nullopt);
  EXPECT_EQ(splitter.pending(), 6u);
  splitter.Feed("1234\r\n%WDT motors stopped\n\r\r*");
  auto a = splitter.Next();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->text, "*TW 001234");
  auto b = splitter.Next();
  ASSERT_TRUE(b);
  EXPECT_EQ(b->text, "%WDT motors stopped");
  EXPECT_EQ(splitter.Next(), std::nullopt);
  EXPECT_EQ(splitter.pending(), 1u);  // the prompt waits for its line end
}

TEST(B12Protocol, CutsOverlongLinesAndFlagsThem) {
  LineSplitter splitter;
  splitter.Feed(std::string(LineSplitter::kMaxLineLength + 50, 'x') + "\nBV 7B\n");
  auto garbage = splitter.Next();
  ASSERT_TRUE(garbage);
  EXPECT_TRUE(garbage->overflowed);
  EXPECT_EQ(garbage->text.size(), LineSplitter::kMaxLineLength);
  auto next = splitter.Next();
  ASSERT_TRUE(next);
  EXPECT_FALSE(next->overflowed);
  EXPECT_EQ(next->text, "BV 7B");
}

TEST(B12Protocol, ParsesPromptsMessagesValuesAndGarbage) {
  EXPECT_TRUE(std::holds_alternative<Prompt>(ParseLine("*")));
  const Reply msg = ParseLine("%WDT motors stopped");
  ASSERT_TRUE(std::holds_alternative<BaseMessage>(msg));
  EXPECT_EQ(std::get<BaseMessage>(msg).text, "WDT motors stopped");
  const Reply tw = ParseLine("*TW 0001a2B3");
  ASSERT_TRUE(std::holds_alternative<TaggedValue>(tw));
  EXPECT_EQ(std::get<TaggedValue>(tw).tag, "TW");
  EXPECT_EQ(std::get<TaggedValue>(tw).value, 0x1A2B3u);
  const Reply clk = ParseLine("CLK 0000ABCD");
  ASSERT_TRUE(std::holds_alternative<TaggedValue>(clk));
  EXPECT_EQ(std::get<TaggedValue>(clk).value, 0xABCDu);
  for (const char* bad : {"TW", "TW xyz", "tw 12", "T 12", "CLK 123456789", "\x01\x02 5", "??"}) {
    EXPECT_TRUE(std::holds_alternative<Unparsed>(ParseLine(bad))) << bad;
  }
}

std::vector<TaggedValue> Report(std::uint32_t clock, std::uint16_t bumps) {
  return {{"CLK", clock}, {"BBS", bumps}, {"BPX", 0x8000}, {"BPY", 0x8010}, {"TPH", 0x0100},
          {"TVE", 0x10},  {"TSF", 0x100}, {"RVE", 0},      {"RSF", 0}};
}

TEST(B12Protocol, AssemblesAStatusReportInTheBasesOrder) {
  ReportAssembler assembler;
  std::optional<StatusReport> done;
  for (const TaggedValue& item : Report(0x1234, 0xFFFE)) {
    ASSERT_FALSE(done.has_value());
    done = assembler.Add(item);
  }
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->clock, 0x1234u);
  EXPECT_EQ(done->bumps, 0xFFFE);
  EXPECT_EQ(done->y, 0x8010);
  EXPECT_EQ(done->heading, 0x0100);
  EXPECT_EQ(done->translate_status, 0x100);
  EXPECT_EQ(assembler.rejected(), 0);
}

TEST(B12Protocol, DiscardsAReportCutShortAndKeepsTheNextOne) {
  ReportAssembler assembler;
  const std::vector<TaggedValue> first = Report(1, 0xFFFF);
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(assembler.Add(first[i]));  // the rest was lost
  std::optional<StatusReport> done;
  for (const TaggedValue& item : Report(2, 0xFFFF)) done = assembler.Add(item);
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->clock, 2u);
  EXPECT_EQ(assembler.rejected(), 1);
  // A value too wide for its 16-bit item spoils the report it is in.
  const std::vector<TaggedValue> third = Report(3, 0xFFFF);
  for (int i = 0; i < 3; ++i) assembler.Add(third[i]);
  EXPECT_FALSE(assembler.Add({"TPH", 0x12345}));
  EXPECT_EQ(assembler.rejected(), 2);
  for (int i = 5; i < 9; ++i) EXPECT_FALSE(assembler.Add(third[i]));
}

}  // namespace
}  // namespace fbn::robot::b12
