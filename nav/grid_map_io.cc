#include "nav/grid_map_io.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fbn::nav {
namespace {

constexpr int kMaxMapSideCells = 1 << 14;
constexpr double kMax8Bit = 255.0;
constexpr double kMax16Bit = 65535.0;

bool IsPassable(char c) { return c == '.' || c == 'G' || c == 'S'; }

GridMapLoad Fail(std::string message) { return {std::nullopt, std::move(message)}; }

}  // namespace

GridMapLoad ParseMovingAiMap(const std::string& text) {
  std::istringstream in(text);
  std::string word, type;
  int height = -1, width = -1;
  if (!(in >> word >> type) || word != "type") return Fail("expected \"type octile\" on line 1");
  for (int k = 0; k < 2; ++k) {
    int value = -1;
    if (!(in >> word >> value)) return Fail("expected \"height H\" and \"width W\" after type");
    if (word == "height") {
      height = value;
    } else if (word == "width") {
      width = value;
    } else {
      return Fail("expected height or width, found \"" + word + "\"");
    }
  }
  if (height <= 0 || width <= 0 || height > kMaxMapSideCells || width > kMaxMapSideCells) {
    return Fail("height and width must be in 1.." + std::to_string(kMaxMapSideCells));
  }
  if (!(in >> word) || word != "map") return Fail("expected \"map\" after width and height");
  std::string line;
  std::getline(in, line);  // rest of the "map" line
  cv::Mat rho(height, width, CV_64FC1);
  for (int y = 0; y < height; ++y) {
    if (!std::getline(in, line)) {
      return Fail("expected " + std::to_string(height) + " map rows, found " + std::to_string(y));
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (static_cast<int>(line.size()) != width) {
      return Fail("map row " + std::to_string(y) + " has " + std::to_string(line.size()) +
                  " characters, expected " + std::to_string(width));
    }
    for (int x = 0; x < width; ++x) rho.at<double>(y, x) = IsPassable(line[x]) ? 1.0 : 0.0;
  }
  return {rho, ""};
}

GridMapLoad LoadGridMap(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) return Fail(path + ": no such file");
  if (std::filesystem::path(path).extension() == ".map") {
    std::ifstream f(path, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    GridMapLoad load = ParseMovingAiMap(s.str());
    if (!load.conductivity) load.error = path + ": " + load.error;
    return load;
  }
  const cv::Mat image = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (image.empty()) return Fail(path + ": not a readable image (or an empty one)");
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    return Fail(path + ": expected an 8- or 16-bit image");
  }
  cv::Mat rho;
  image.convertTo(rho, CV_64F, 1.0 / (image.depth() == CV_8U ? kMax8Bit : kMax16Bit));
  return {rho, ""};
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
