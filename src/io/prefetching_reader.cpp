#include <rgbdvio/io/prefetching_reader.h>

#include <rgbdvio/error.h>

namespace rgbdvio {
namespace {
constexpr size_t kMaxImuAhead = 1 << 16;
}  // namespace

PrefetchingReader::PrefetchingReader(std::unique_ptr<DatasetReader> inner, size_t max_frames_ahead)
    : DatasetReader(50), inner_(std::move(inner)), max_frames_ahead_(max_frames_ahead) {
  if (!inner_) throw InputError("PrefetchingReader: no dataset to read");
  if (max_frames_ahead_ < 1) throw InputError("PrefetchingReader: max_frames_ahead must be at least 1");
  worker_ = std::thread([this] { produce(); });
}

PrefetchingReader::~PrefetchingReader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void PrefetchingReader::produce() {
  try {
    for (;;) {
      SensorEvent ev;
      if (!inner_->next(&ev)) break;
      const bool is_frame = ev.kind == SensorEvent::Kind::frame;
      std::unique_lock<std::mutex> lock(mutex_);
      // Decoded frames are the budget; IMU samples are small and only bounded against runaway.
      cv_.wait(lock, [&] {
        return stop_ || (is_frame ? frames_queued_ < max_frames_ahead_ : queue_.size() - frames_queued_ < kMaxImuAhead);
      });
      if (stop_) return;
      queue_.push_back(std::move(ev));
      frames_queued_ += is_frame ? 1 : 0;
      lock.unlock();
      cv_.notify_all();
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
  }
  cv_.notify_all();
}

bool PrefetchingReader::next(SensorEvent* event) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return !queue_.empty() || finished_; });
  if (queue_.empty()) {
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;  // thrown once; the stream then ends
      std::rethrow_exception(e);
    }
    return false;
  }
  *event = std::move(queue_.front());
  queue_.pop_front();
  if (event->kind == SensorEvent::Kind::frame) {
    --frames_queued_;
    ++frames_read_;
  } else {
    ++imu_read_;
  }
  lock.unlock();
  cv_.notify_all();
  return true;
}

}  // namespace rgbdvio
