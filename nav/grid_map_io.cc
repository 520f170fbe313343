#include "nav/grid_map_io.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/input_file.h"

namespace fbn::nav {
namespace {

constexpr double kMax8Bit = 255.0;
constexpr double kMax16Bit = 65535.0;

bool IsPassable(char c) { return c == '.' || c == 'G' || c == 'S'; }

GridMapLoad Fail(std::string message) { return {std::nullopt, std::move(message)}; }

std::string At(int line) { return "line " + std::to_string(line) + ": "; }

/// `text` cut to its first kMaxQuotedChars characters.
std::string Shortened(const std::string& text) {
  constexpr std::size_t kMaxQuotedChars = 40;
  return text.size() <= kMaxQuotedChars ? text : text.substr(0, kMaxQuotedChars) + "...";
}

std::string Quoted(const std::string& text) { return "\"" + Shortened(text) + "\""; }

/// The lines of a .map, numbered from 1, without their line ends.
class MapLines {
 public:
  explicit MapLines(const std::string& text) : in_(text) {}
  bool Next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  /// The next line that is not blank.
  bool NextNonBlank(std::string& line) {
    while (Next(line)) {
      if (line.find_first_not_of(" \t") != std::string::npos) return true;
    }
    return false;
  }
  int number() const { return number_; }

 private:
  std::istringstream in_;
  int number_ = 0;
};

/// The size a .map header declares, and the lines it was declared on.
struct MapSize {
  int height = 0, width = 0;
  int height_line = 0, width_line = 0;
};

/// Why a grid of this size is refused; empty when it is accepted.
std::string GridSizeProblem(std::int64_t width, std::int64_t height) {
  if (width > kMaxGridSideCells || height > kMaxGridSideCells) {
    return std::to_string(width) + "x" + std::to_string(height) +
           " cells: each side must be at most " + std::to_string(kMaxGridSideCells);
  }
  if (width * height > kMaxGridCells) {
    return std::to_string(width) + "x" + std::to_string(height) + " = " +
           std::to_string(width * height) + " cells, over the limit of " +
           std::to_string(kMaxGridCells) + " cells";
  }
  return {};
}

/// Reads one "height H" or "width W" line into `size`; an error message, or empty.
std::string ReadSizeLine(const std::string& line, int number, MapSize& size) {
  std::istringstream words(line);
  std::string key, value_text, extra;
  words >> key >> value_text;
  if (key != "height" && key != "width") {
    return At(number) + "expected \"height H\", \"width W\" or \"map\", found " + Quoted(line);
  }
  const bool is_height = key == "height";
  int& line_of = is_height ? size.height_line : size.width_line;
  if (line_of != 0) {
    return At(number) + "\"" + key + "\" given twice (first on line " + std::to_string(line_of) +
           ")";
  }
  int value = 0;
  const char* end = value_text.data() + value_text.size();
  const auto [ptr, ec] = std::from_chars(value_text.data(), end, value);
  if (value_text.empty() || ptr != end || (words >> extra)) {
    return At(number) + "expected \"" + key + "\" and a whole number, found " + Quoted(line);
  }
  if (ec != std::errc() || value < 1 || value > kMaxGridSideCells) {
    return At(number) + key + " " + Shortened(value_text) + " must be in 1.." +
           std::to_string(kMaxGridSideCells);
  }
  line_of = number;
  (is_height ? size.height : size.width) = value;
  return {};
}

/// Reads the header: "type T", height and width (either order, each once), "map".
std::string ReadMapHeader(MapLines& lines, MapSize& size) {
  std::string line, word;
  if (!lines.NextNonBlank(line) || !(std::istringstream(line) >> word) || word != "type") {
    return At(std::max(1, lines.number())) + "expected \"type octile\"";
  }
  for (;;) {
    if (!lines.NextNonBlank(line)) {
      return At(lines.number() + 1) + "expected \"height H\", \"width W\" and \"map\"";
    }
    if (std::istringstream(line) >> word && word == "map") break;
    if (std::string problem = ReadSizeLine(line, lines.number(), size); !problem.empty()) {
      return problem;
    }
  }
  if (size.height_line == 0 || size.width_line == 0) {
    return At(lines.number()) + "expected \"height H\" and \"width W\" before \"map\"";
  }
  return {};
}

}  // namespace

GridMapLoad ParseMovingAiMap(const std::string& text) {
  MapLines lines(text);
  MapSize size;
  if (std::string problem = ReadMapHeader(lines, size); !problem.empty()) return Fail(problem);
  if (std::string problem = GridSizeProblem(size.width, size.height); !problem.empty()) {
    return Fail(At(std::max(size.height_line, size.width_line)) + problem);
  }
  cv::Mat rho(size.height, size.width, CV_64FC1);
  std::string line;
  for (int y = 0; y < size.height; ++y) {
    if (!lines.Next(line)) {
      return Fail(At(lines.number() + 1) + "expected " + std::to_string(size.height) +
                  " map rows, found " + std::to_string(y));
    }
    if (static_cast<int>(line.size()) != size.width) {
      return Fail(At(lines.number()) + "map row " + std::to_string(y) + " has " +
                  std::to_string(line.size()) + " characters, expected " +
                  std::to_string(size.width));
    }
    for (int x = 0; x < size.width; ++x) rho.at<double>(y, x) = IsPassable(line[x]) ? 1.0 : 0.0;
  }
  return {rho, ""};
}

GridMapLoad LoadGridMap(const std::string& path) {
  try {
    if (std::filesystem::path(path).extension() == ".map") {
      GridMapLoad load = ParseMovingAiMap(ReadInputFile(path, kMaxMapFileBytes));
      if (!load.conductivity) load.error = path + ": " + load.error;
      return load;
    }
    const cv::Mat image =
        ReadImageFile(path, kMaxGridCells, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
    if (std::string problem = GridSizeProblem(image.cols, image.rows); !problem.empty()) {
      return Fail(path + ": " + problem);
    }
    if (image.depth() != CV_8U && image.depth() != CV_16U) {
      return Fail(path + ": expected an 8- or 16-bit image");
    }
    cv::Mat rho;
    image.convertTo(rho, CV_64F, 1.0 / (image.depth() == CV_8U ? kMax8Bit : kMax16Bit));
    return {rho, ""};
  } catch (const InputFileError& e) {
    return Fail(e.what());
  }
}

std::optional<std::vector<ScenarioProblem>> ParseScenario(const std::string& text,
                                                          std::string* error) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line.rfind("version", 0) != 0) {
    if (error) *error = "expected \"version 1\" on line 1";
    return std::nullopt;
  }
  std::vector<ScenarioProblem> problems;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(line);
    ScenarioProblem p;
    if (!(fields >> p.bucket >> p.map >> p.map_width >> p.map_height >> p.start.x >> p.start.y >>
          p.goal.x >> p.goal.y >> p.optimal_length_cells)) {
      if (error) *error = "line " + std::to_string(number) + ": expected 9 fields";
      return std::nullopt;
    }
    problems.push_back(p);
  }
  return problems;
}

cv::Mat ConductivityToImage(const cv::Mat& conductivity) {
  cv::Mat image;
  conductivity.convertTo(image, CV_8U, kMax8Bit);
  return image;
}

}  // namespace fbn::nav
