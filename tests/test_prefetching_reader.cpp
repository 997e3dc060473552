// PrefetchingReader: the same stream as the reader it wraps, errors at the same place, and no
// hang when the consumer stops early.
#include <rgbdvio/error.h>
#include <rgbdvio/io/prefetching_reader.h>

#include <gtest/gtest.h>

#include <memory>
#include <vector>

namespace rgbdvio {
namespace {

// Four IMU samples per frame; throws DataError at event `fail_at` (< 0: never).
class CountingReader : public DatasetReader {
 public:
  CountingReader(int events, int fail_at) : DatasetReader(10), events_(events), fail_at_(fail_at) {}
  bool next(SensorEvent* ev) override {
    if (k_ == fail_at_) throw DataError("event " + std::to_string(k_) + " is corrupt");
    if (k_ >= events_) return false;
    const int64_t t = 1000 * static_cast<int64_t>(k_);
    if (k_ % 5 == 4) {
      ev->kind = SensorEvent::Kind::frame;
      ev->frame.t_ns = t;
      ev->frame.image = cv::Mat(4, 4, CV_8UC1, cv::Scalar(k_ % 256));
    } else {
      ev->kind = SensorEvent::Kind::imu;
      ev->imu.t_ns = t;
    }
    ++k_;
    return true;
  }
  const SensorCalibration* calibration() const override { return nullptr; }
  std::optional<Trajectory> groundTruth() const override { return std::nullopt; }
  std::string description() const override { return "counting"; }
  DatasetContents contents() const override { return {}; }
  size_t frameCount() const override { return static_cast<size_t>(events_ / 5); }

 private:
  int events_;
  int fail_at_;
  int k_ = 0;
};

std::vector<int64_t> stamps(DatasetReader& r, std::vector<int>* pixel = nullptr) {
  std::vector<int64_t> t;
  SensorEvent ev;
  while (r.next(&ev)) {
    const bool frame = ev.kind == SensorEvent::Kind::frame;
    t.push_back(frame ? ev.frame.t_ns : ev.imu.t_ns);
    if (frame && pixel != nullptr) pixel->push_back(ev.frame.image.at<uint8_t>(0, 0));
  }
  return t;
}

TEST(PrefetchingReader, DeliversTheInnerStreamUnchanged) {
  CountingReader plain(5000, -1);
  std::vector<int> px_plain, px_pref;
  const auto a = stamps(plain, &px_plain);
  PrefetchingReader pref(std::make_unique<CountingReader>(5000, -1), 3);
  const auto b = stamps(pref, &px_pref);
  EXPECT_EQ(a, b);
  EXPECT_EQ(px_plain, px_pref);
  EXPECT_EQ(pref.framesRead(), 1000u);
  EXPECT_EQ(pref.imuSamplesRead(), 4000u);
  EXPECT_EQ(pref.frameCount(), 1000u);
  SensorEvent ev;
  EXPECT_FALSE(pref.next(&ev));  // stays at the end
}

TEST(PrefetchingReader, RethrowsTheInnerErrorWhereItHappened) {
  PrefetchingReader pref(std::make_unique<CountingReader>(100, 37), 2);
  SensorEvent ev;
  int delivered = 0;
  try {
    while (pref.next(&ev)) ++delivered;
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("event 37"), std::string::npos);
  }
  EXPECT_EQ(delivered, 37);
  EXPECT_FALSE(pref.next(&ev));
}

TEST(PrefetchingReader, StopsCleanlyWhenTheConsumerLeavesEarly) {
  for (int k = 0; k < 20; ++k) {
    PrefetchingReader pref(std::make_unique<CountingReader>(100000, -1), 1);
    SensorEvent ev;
    for (int i = 0; i < k; ++i) ASSERT_TRUE(pref.next(&ev));
  }  // the destructor must join the producer, which is blocked on a full queue
  EXPECT_THROW(PrefetchingReader(nullptr, 4), InputError);
  EXPECT_THROW(PrefetchingReader(std::make_unique<CountingReader>(1, -1), 0), InputError);
}

}  // namespace
}  // namespace rgbdvio
