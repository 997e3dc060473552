// EventFanout: every branch yields the source's events in order, whatever the pace at which
// the branches are read; read in step, it holds only a few events; a fault injector on one
// branch does not change the images another branch sees.
#include <rgbdvio/error.h>
#include <rgbdvio/io/event_fanout.h>
#include <rgbdvio/io/fault_injection.h>

#include "synthetic_stream_reader.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <memory>
#include <vector>

namespace rgbdvio {
namespace {

using CountingStream = test::SyntheticStreamReader;

int64_t stamp(const SensorEvent& e) {
  return e.kind == SensorEvent::Kind::imu ? e.imu.t_ns : e.frame.t_ns;
}

TEST(EventFanout, EveryBranchYieldsTheSourceOnceReadInAnyOrder) {
  int reads = 0;
  EventFanout fanout(std::make_unique<CountingStream>(2.0, &reads));
  std::vector<std::unique_ptr<DatasetReader>> branch;
  for (int k = 0; k < 3; ++k) branch.push_back(fanout.addBranch());
  std::vector<std::vector<SensorEvent>> got(3);
  SensorEvent ev;
  // Branch 0 reads 5 events per turn, branch 1 one, branch 2 waits until the end.
  bool more = true;
  while (more) {
    more = false;
    for (int k = 0; k < 5 && branch[0]->next(&ev); ++k) got[0].push_back(ev), more = true;
    if (branch[1]->next(&ev)) got[1].push_back(ev), more = true;
  }
  while (branch[2]->next(&ev)) got[2].push_back(ev);
  EXPECT_FALSE(branch[2]->next(&ev));
  int plain_reads = 0;
  CountingStream plain(2.0, &plain_reads);
  std::vector<SensorEvent> expected;
  while (plain.next(&ev)) expected.push_back(ev);
  EXPECT_EQ(reads, plain_reads) << "the source must be read exactly once";
  for (size_t b = 0; b < 3; ++b) {
    ASSERT_EQ(got[b].size(), expected.size()) << "branch " << b;
    for (size_t i = 0; i < expected.size(); ++i) {
      ASSERT_EQ(got[b][i].kind, expected[i].kind);
      ASSERT_EQ(stamp(got[b][i]), stamp(expected[i])) << "branch " << b << " event " << i;
    }
    EXPECT_EQ(branch[b]->framesRead(), 61u);
  }
  EXPECT_EQ(fanout.buffered(), 0u);
  EXPECT_THROW(fanout.addBranch(), InputError);
  EXPECT_THROW(EventFanout(nullptr), InputError);
}

TEST(EventFanout, ReadInStepItHoldsFewEventsAndFaultsStayInTheirBranch) {
  int reads = 0;
  EventFanout fanout(std::make_unique<CountingStream>(3.0, &reads));
  std::unique_ptr<DatasetReader> clean = fanout.addBranch();
  // The other branch blanks every image and scales depth; the clean one must see originals.
  FaultInjectingReader faulty(fanout.addBranch(), parseFaultPlan("blank=0:10,depth_scale=0.02"));
  std::unique_ptr<DatasetReader> released = fanout.addBranch();
  released.reset();  // a branch gone early holds nothing back
  SensorEvent a, b;
  size_t frames = 0, most_buffered = 0;
  while (clean->next(&a)) {
    ASSERT_TRUE(faulty.next(&b));
    most_buffered = std::max(most_buffered, fanout.buffered());
    if (a.kind != SensorEvent::Kind::frame) continue;
    ++frames;
    cv::Scalar mean_a, sd_a, mean_b, sd_b;
    cv::meanStdDev(a.frame.image, mean_a, sd_a);
    cv::meanStdDev(b.frame.image, mean_b, sd_b);
    EXPECT_GT(sd_a[0], 30.0) << "the blanking reached the clean branch";
    EXPECT_LT(sd_b[0], 1e-9);
    EXPECT_FLOAT_EQ(a.frame.depth.at<float>(3, 3), 2.0f) << "the depth scaling reached the clean branch";
    EXPECT_NEAR(b.frame.depth.at<float>(3, 3), 2.04f, 1e-5);
  }
  EXPECT_FALSE(faulty.next(&b));
  EXPECT_EQ(frames, 91u);
  EXPECT_LE(most_buffered, 1u);
}

}  // namespace
}  // namespace rgbdvio
