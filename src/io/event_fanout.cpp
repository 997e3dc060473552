#include <rgbdvio/io/event_fanout.h>

#include <rgbdvio/error.h>

#include <algorithm>
#include <limits>
#include <string>

namespace rgbdvio {

class EventFanout::Branch : public DatasetReader {
 public:
  Branch(EventFanout& fanout, size_t index) : DatasetReader(1), fanout_(fanout), index_(index) {}
  ~Branch() override { fanout_.release(index_); }
  Branch(const Branch&) = delete;
  Branch& operator=(const Branch&) = delete;
  bool next(SensorEvent* event) override {
    if (!fanout_.fetch(index_, event)) return false;
    ++(event->kind == SensorEvent::Kind::imu ? imu_read_ : frames_read_);
    return true;
  }
  const SensorCalibration* calibration() const override { return fanout_.source_->calibration(); }
  std::optional<Trajectory> groundTruth() const override { return fanout_.source_->groundTruth(); }
  std::string description() const override { return fanout_.source_->description(); }
  DatasetContents contents() const override { return fanout_.source_->contents(); }
  size_t frameCount() const override { return fanout_.source_->frameCount(); }

 private:
  EventFanout& fanout_;
  const size_t index_;
};

EventFanout::EventFanout(std::unique_ptr<DatasetReader> source) : source_(std::move(source)) {
  if (!source_) throw InputError("EventFanout: no dataset to read");
}

std::unique_ptr<DatasetReader> EventFanout::addBranch() {
  if (buffer_start_ > 0 || !buffer_.empty() || source_done_) {
    throw InputError("EventFanout: a branch must be added before the first event is read");
  }
  cursor_.push_back(0);
  return std::make_unique<Branch>(*this, cursor_.size() - 1);
}

void EventFanout::release(size_t branch) {
  cursor_[branch] = std::numeric_limits<size_t>::max();
  dropReadByAll();
}

void EventFanout::dropReadByAll() {
  const size_t slowest = *std::min_element(cursor_.begin(), cursor_.end());
  while (!buffer_.empty() && buffer_start_ < slowest) {
    buffer_.pop_front();
    ++buffer_start_;
  }
}

bool EventFanout::fetch(size_t branch, SensorEvent* event) {
  size_t& at = cursor_[branch];
  if (at == buffer_start_ + buffer_.size()) {
    if (source_done_) return false;
    SensorEvent fresh;
    if (!source_->next(&fresh)) {
      source_done_ = true;
      return false;
    }
    buffer_.push_back(std::move(fresh));
  }
  *event = buffer_[at - buffer_start_];
  const bool was_slowest = at == buffer_start_;
  ++at;
  if (was_slowest) dropReadByAll();
  return true;
}

}  // namespace rgbdvio
