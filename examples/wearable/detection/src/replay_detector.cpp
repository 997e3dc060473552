#include <wroma/replay_detector.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

namespace wroma {

namespace {

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

ReplayDetector::ReplayDetector(const std::string& path, int64_t max_dt_ns) : max_dt_ns_(max_dt_ns) {
  if (max_dt_ns < 0) throw rgbdvio::ConfigError("ReplayDetector: max_dt_ns must be >= 0");
  std::ifstream in(path);
  if (!in) throw rgbdvio::DataError("ReplayDetector: cannot open " + path);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#' || t.rfind("t_ns", 0) == 0) continue;
    const std::vector<std::string> c = splitCsv(t);
    const auto bad = [&](const std::string& why) {
      return rgbdvio::DataError(path + ":" + std::to_string(line_no) + ": " + why +
                                " (expected t_ns,class_id,label,score,x,y,w,h)");
    };
    if (c.size() != 8) throw bad("found " + std::to_string(c.size()) + " fields");
    Detection d;
    int64_t t_ns = 0;
    try {
      size_t used = 0;
      t_ns = std::stoll(trim(c[0]), &used);
      if (used != trim(c[0]).size()) throw bad("t_ns is not an integer");
      d.class_id = std::stoi(trim(c[1]));
      d.label = trim(c[2]);
      d.score = std::stof(trim(c[3]));
      d.box = cv::Rect2f(std::stof(trim(c[4])), std::stof(trim(c[5])), std::stof(trim(c[6])), std::stof(trim(c[7])));
    } catch (const rgbdvio::DataError&) {
      throw;
    } catch (const std::exception&) {
      throw bad("a field is not a number");
    }
    if (!(d.score >= 0.0f && d.score <= 1.0f)) throw bad("score outside [0, 1]");
    if (!(d.box.width > 0.0f && d.box.height > 0.0f) || !std::isfinite(d.box.x) || !std::isfinite(d.box.y)) {
      throw bad("box needs finite x, y and positive w, h");
    }
    by_time_[t_ns].push_back(d);
  }
  for (auto& [stamp, dets] : by_time_) {
    std::stable_sort(dets.begin(), dets.end(),
                     [](const Detection& a, const Detection& b) { return a.score > b.score; });
  }
}

std::vector<Detection> ReplayDetector::detect(const cv::Mat& /*bgr*/, int64_t t_ns) {
  if (by_time_.empty()) return {};
  auto it = by_time_.lower_bound(t_ns);
  auto best = by_time_.end();
  int64_t best_dt = max_dt_ns_ + 1;
  if (it != by_time_.end() && it->first - t_ns < best_dt) {
    best = it;
    best_dt = it->first - t_ns;
  }
  if (it != by_time_.begin()) {
    auto prev = std::prev(it);
    if (t_ns - prev->first < best_dt) best = prev;
  }
  return best == by_time_.end() ? std::vector<Detection>{} : best->second;
}

void writeDetectionsCsvHeader(std::ostream& out) {
  out << "t_ns,class_id,label,score,x,y,w,h\n";
}

void writeDetectionsCsv(std::ostream& out, int64_t t_ns, const std::vector<Detection>& detections) {
  for (const Detection& d : detections) {
    std::string label = d.label;
    std::replace(label.begin(), label.end(), ',', ' ');
    out << t_ns << ',' << d.class_id << ',' << label << ',' << std::setprecision(6) << d.score << ',' << d.box.x << ','
        << d.box.y << ',' << d.box.width << ',' << d.box.height << '\n';
  }
}

}  // namespace wroma
