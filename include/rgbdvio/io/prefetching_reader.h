// Decodes a dataset ahead of its consumer on a second thread. Reading a recorded sequence is
// mostly PNG decoding (zlib), which costs as much CPU as the estimator itself; on a machine
// with a spare core it then overlaps with the estimation instead of adding to it.
#pragma once

#include <rgbdvio/io/dataset_reader.h>

#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

namespace rgbdvio {

class PrefetchingReader : public DatasetReader {
 public:
  /// Keeps at most `max_frames_ahead` decoded frames (and the IMU samples between them)
  /// queued. Throws InputError for a null reader or a capacity below 1.
  explicit PrefetchingReader(std::unique_ptr<DatasetReader> inner, size_t max_frames_ahead = 8);
  ~PrefetchingReader() override;
  PrefetchingReader(const PrefetchingReader&) = delete;
  PrefetchingReader& operator=(const PrefetchingReader&) = delete;

  /// The inner reader's events in its order; an exception the inner reader threw is rethrown
  /// here, at the position in the stream where it happened.
  bool next(SensorEvent* event) override;
  const SensorCalibration* calibration() const override { return inner_->calibration(); }
  std::optional<Trajectory> groundTruth() const override { return inner_->groundTruth(); }
  std::string description() const override { return inner_->description(); }
  DatasetContents contents() const override { return inner_->contents(); }
  size_t frameCount() const override { return inner_->frameCount(); }

 private:
  void produce();

  std::unique_ptr<DatasetReader> inner_;
  const size_t max_frames_ahead_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<SensorEvent> queue_;
  size_t frames_queued_ = 0;
  bool finished_ = false;  ///< the producer has stopped (end of stream or error)
  bool stop_ = false;      ///< the consumer is gone
  std::exception_ptr error_;
  std::thread worker_;
};

}  // namespace rgbdvio
