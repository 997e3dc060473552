#include <rgbdvio/io/yaml_file.h>

#include <rgbdvio/error.h>

#include <opencv2/core.hpp>

#include <fstream>
#include <stdexcept>
#include <vector>

namespace rgbdvio {
namespace {

// The line without its comment ('#' at the start or after a blank, outside quotes).
std::string stripComment(const std::string& line) {
  char quote = 0;
  for (size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quote != 0) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (k == 0 || line[k - 1] == ' ' || line[k - 1] == '\t')) {
      return line.substr(0, k);
    }
  }
  return line;
}

}  // namespace

void checkYamlLayout(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::vector<size_t> levels;  // indentation of the enclosing block lines
  int flow_depth = 0;          // open [ and { carried over from previous lines
  std::string raw;
  for (int line_no = 1; std::getline(in, raw); ++line_no) {
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    if (line_no == 1 && raw.rfind("%YAML", 0) == 0) continue;
    if (raw.rfind("---", 0) == 0 || raw.rfind("...", 0) == 0) continue;
    const std::string line = stripComment(raw);
    const size_t first = line.find_first_not_of(' ');
    if (line.find_first_not_of(" \t") == std::string::npos) continue;  // blank or comment only
    const auto where = [&] { return path + ":" + std::to_string(line_no) + ": "; };
    if (flow_depth == 0) {
      if (line[first] == '\t') throw ConfigError(where() + "a tab indents the line (YAML allows spaces only)");
      if (levels.empty() || first > levels.back()) {
        levels.push_back(first);  // a child block opens
      } else {
        while (!levels.empty() && levels.back() > first) levels.pop_back();
        if (levels.empty() || levels.back() != first) {
          throw ConfigError(where() + "the indentation (" + std::to_string(first) +
                            " spaces) matches no enclosing block");
        }
      }
    }
    char quote = 0;
    for (size_t k = first; k < line.size(); ++k) {
      const char c = line[k];
      if (quote != 0) {
        if (c == quote) quote = 0;
        continue;
      }
      if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '[' || c == '{') {
        ++flow_depth;
      } else if (c == ']' || c == '}') {
        if (--flow_depth < 0) throw ConfigError(where() + "'" + std::string(1, c) + "' closes nothing");
      }
    }
  }
  if (flow_depth > 0) throw ConfigError(path + ": a '[' or '{' is never closed");
}

cv::FileStorage openYamlFile(const std::string& path) {
  if (!std::ifstream(path).good()) throw ConfigError(path + ": cannot open the file");
  checkYamlLayout(path);
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) throw ConfigError(path + ": not a readable OpenCV YAML file");
    return fs;
  } catch (const cv::Exception& e) {
    throw ConfigError(path + ": YAML parse error: " + e.what());
  } catch (const std::logic_error& e) {  // OpenCV's parser lets std::length_error out on some garbage
    throw ConfigError(path + ": YAML parse error: " + e.what());
  }
}

}  // namespace rgbdvio
