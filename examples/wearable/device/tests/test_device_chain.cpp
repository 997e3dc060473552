// The device loop's chain without a dataset: estimator status and detections in, sentences and
// haptic frames out through the in-process link to the virtual haptic unit (the sketch's
// decoder), as wroma_device_loop wires it.
#include <wroma/byte_transport.h>
#include <wroma/command_scheduler.h>
#include <wroma/guidance.h>
#include <wroma/haptic_link.h>
#include <wroma/safety.h>
#include <wroma/speech.h>

#include <gtest/gtest.h>

#include <sstream>

namespace wroma {
namespace {

using S = rgbdvio::EstimatorStatus;

TEST(DeviceChain, PausesWhileInitializingGuidesThenStopsMotorsWhenTrackingIsLost) {
  const rgbdvio::PinholeCamera cam(640, 480, 500, 500, 320, 240);
  Guidance guidance(cam, rgbdvio::Transform::identity());
  SafetyMonitor safety;
  CommandScheduler scheduler;
  std::ostringstream log_text;
  TextLogSpeech speech(log_text);
  InProcessLoopback wire;
  HapticLink link(wire);
  VirtualHapticDevice unit(wire);

  Detection bowl;
  bowl.class_id = 45;
  bowl.label = "bowl";
  bowl.score = 0.9f;
  bowl.box = cv::Rect2f(400, 220, 40, 40);  // centre (420, 240): right of the image centre
  const cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(1.2f));

  std::vector<DeviceCommand> out;
  std::vector<uint8_t> motors_after;
  for (int i = 0; i <= 80; ++i) {  // 8 s at 10 Hz
    const int64_t t = i * 100'000'000LL;
    const S status = i < 10 ? S::initializing : (i >= 60 ? S::imu_only : S::ok);
    const SafetyState s = safety.update(t, status);
    GuidanceOutput g;
    g.t_ns = t;
    if (status != S::initializing) g = guidance.update(t, rgbdvio::Transform::identity(), {bowl}, depth);
    if (auto c = scheduler.update(g, s)) {
      if (c->has_haptic) link.send(c->haptic);
      speech.say(t, c->text);
      unit.poll(static_cast<uint32_t>(t / 1'000'000));
      motors_after.push_back(unit.motorsAt(static_cast<uint32_t>(t / 1'000'000)));
      out.push_back(*c);
    }
  }
  ASSERT_GE(out.size(), 4u);
  EXPECT_TRUE(out[0].paused);  // t = 0: initializing
  EXPECT_EQ(out[0].text, "starting, move the device slowly");
  EXPECT_EQ(motors_after[0], 0);
  // Guidance resumes after 3 good frames and 3 confirming detections: frame 12, t = 1.2 s.
  size_t k = 1;
  while (k < out.size() && out[k].paused) ++k;
  ASSERT_LT(k, out.size());
  EXPECT_EQ(out[k].t_ns, 1'200'000'000LL);
  EXPECT_EQ(out[k].text, "bowl found, 1.2 metres ahead, move right");
  EXPECT_EQ(motors_after[k], motor::kRight);
  // IMU-only from 6.0 s: after the 0.5 s grace the pause comes at once, motors stopped.
  const DeviceCommand& last = out.back();
  EXPECT_TRUE(last.paused);
  EXPECT_EQ(last.text, "tracking lost, scan slowly");
  EXPECT_EQ(last.t_ns, 6'600'000'000LL);
  EXPECT_EQ(motors_after.back(), 0);
  EXPECT_EQ(unit.framesAccepted(), link.framesSent());
  EXPECT_NE(log_text.str().find("6.600\ttracking lost, scan slowly"), std::string::npos);
}

}  // namespace
}  // namespace wroma
