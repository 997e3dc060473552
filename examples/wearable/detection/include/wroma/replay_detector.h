// Replays detections recorded earlier (by the device loop's --record-detections, or labelled
// by hand) from a CSV file, so guidance can be rerun on a recording without the network.
//   t_ns,class_id,label,score,x,y,w,h      (box: top-left corner and size, pixels)
// One row per detection; a frame with no row has no detection. '#' lines and a header row
// starting with "t_ns" are skipped.
#pragma once

#include <wroma/detector.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace wroma {

class ReplayDetector : public Detector {
 public:
  /// Throws rgbdvio::DataError naming the file and line of a malformed row.
  /// `max_dt_ns`: a frame takes the rows of the nearest recorded stamp within this distance.
  explicit ReplayDetector(const std::string& csv_path, int64_t max_dt_ns = 5'000'000);
  std::vector<Detection> detect(const cv::Mat& bgr, int64_t t_ns) override;
  std::string name() const override { return "replay"; }
  size_t stampCount() const { return by_time_.size(); }

 private:
  std::map<int64_t, std::vector<Detection>> by_time_;
  int64_t max_dt_ns_;
};

/// Appends rows in ReplayDetector's format (the header when `write_header`).
void writeDetectionsCsv(std::ostream& out, int64_t t_ns, const std::vector<Detection>& detections);
void writeDetectionsCsvHeader(std::ostream& out);

}  // namespace wroma
