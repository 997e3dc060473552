// One dataset read once and handed to several consumers in the same process: each branch is a
// DatasetReader that yields every event of the source, in order. The benchmark suite runs four
// estimator modes and a fault campaign over the same sequences; with a fan-out each frame is
// decoded once for all of them instead of once per run (decoding a PNG frame costs more CPU
// than estimating on it).
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <deque>
#include <memory>
#include <vector>

namespace rgbdvio {

class EventFanout {
 public:
  /// Throws InputError for a null source.
  explicit EventFanout(std::unique_ptr<DatasetReader> source);
  EventFanout(const EventFanout&) = delete;
  EventFanout& operator=(const EventFanout&) = delete;

  /// A new branch, to be made before the first event is read (InputError after). It refers to
  /// this fan-out, which must outlive it; once destroyed, it holds back no events. The branches
  /// share the images (cv::Mat reference counting): whoever reads a branch must not write into
  /// an image's pixels (FaultInjectingReader makes new images). Not thread-safe: one thread
  /// reads all branches. Events are kept until the slowest branch has read them, so branches
  /// should be read in step (e.g. one event each in turn).
  std::unique_ptr<DatasetReader> addBranch();
  /// Events held for branches that are behind.
  size_t buffered() const { return buffer_.size(); }
  const DatasetReader& source() const { return *source_; }

 private:
  class Branch;
  bool fetch(size_t branch, SensorEvent* event);
  void release(size_t branch);
  void dropReadByAll();

  std::unique_ptr<DatasetReader> source_;
  std::vector<size_t> cursor_;  // stream index of each branch's next event; SIZE_MAX: released
  std::deque<SensorEvent> buffer_;
  size_t buffer_start_ = 0;  // stream index of buffer_.front()
  bool source_done_ = false;
};

}  // namespace rgbdvio
