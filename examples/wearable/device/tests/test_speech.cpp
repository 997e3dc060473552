// Speech: the sentences, the text log, the command schedule, and WAV output through espeak-ng
// when the build has it.
#include <wroma/command_scheduler.h>
#include <wroma/speech.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace wroma {
namespace {

GuidanceOutput pointCommand(double x, double y, double z) {
  Guidance g(rgbdvio::PinholeCamera(640, 480, 500, 500, 320, 240), rgbdvio::Transform::identity());
  GuidanceOutput out = g.commandForPoint({x, y, z});
  out.target_case = TargetCase::in_view_depth;
  return out;
}

TEST(Speech, SentencesForEachCommand) {
  GuidanceOutput g = pointCommand(0.0, 0.0, 1.2);
  g.newly_found = true;
  EXPECT_EQ(guidanceSentence(g, "bowl"), "bowl found, 1.2 metres ahead, forward, 1.2 metres");
  g = pointCommand(0.3, 0.0, 1.0);
  EXPECT_EQ(guidanceSentence(g, "bowl"), "move right");
  g = pointCommand(-0.3, 0.3, 1.0);
  EXPECT_EQ(guidanceSentence(g, "bowl"), "move down left");
  g = pointCommand(0.0, 0.0, -0.5);
  EXPECT_EQ(guidanceSentence(g, "cup"), "move backward");
  g = pointCommand(0.0, 0.0, 0.05);
  EXPECT_EQ(guidanceSentence(g, "cup"), "cup reached");
  GuidanceOutput far;
  far.kind = CommandKind::walk_forward;
  far.range_known = false;
  far.target_case = TargetCase::in_view_far;
  EXPECT_EQ(guidanceSentence(far, "bowl"), "walk forward, target far away");
  far.newly_found = true;
  EXPECT_EQ(guidanceSentence(far, "bowl"), "bowl found, far away, walk forward");
  GuidanceOutput unsure = pointCommand(0.5, 0.0, 2.0);
  unsure.target_case = TargetCase::remembered;
  unsure.target_uncertain = true;
  EXPECT_EQ(guidanceSentence(unsure, "bowl"), "move right, bowl position uncertain");
  EXPECT_EQ(guidanceSentence(GuidanceOutput{}, "bowl"), "searching for the bowl, scan slowly");
}

TEST(Speech, TextLogWritesStampedLines) {
  std::ostringstream os;
  TextLogSpeech log(os);
  log.say(1'234'000'000, "move right");
  log.say(3'000'000'000, "tracking lost, scan slowly");
  EXPECT_EQ(os.str(), "1.234\tmove right\n3.000\ttracking lost, scan slowly\n");
  EXPECT_THROW(TextLogSpeech("/nonexistent-dir/x.txt"), rgbdvio::DataError);
}

TEST(Speech, SchedulerEmitsEveryPeriodAndAtOnceOnLossOrDetection) {
  SchedulerOptions o;
  o.period_s = 2.0;
  CommandScheduler s(o);
  SafetyState ok;
  ok.guidance_allowed = true;
  ok.reason = SafetyReason::ok;
  SafetyState lost;
  lost.guidance_allowed = false;
  lost.reason = SafetyReason::lost;
  lost.message = "tracking lost, scan slowly";

  GuidanceOutput g = pointCommand(0.3, 0.0, 1.0);
  int emitted = 0;
  std::vector<int64_t> times;
  for (int i = 0; i <= 60; ++i) {  // 6 s at 10 Hz
    g.t_ns = i * 100'000'000LL;
    if (auto c = s.update(g, ok)) {
      ++emitted;
      times.push_back(c->t_ns);
      EXPECT_EQ(c->haptic.motors, motor::kRight);
      EXPECT_EQ(c->haptic.duration_ms, 1000);
    }
  }
  EXPECT_EQ(emitted, 4);  // 0, 2, 4, 6 s
  EXPECT_EQ(times.back(), 6'000'000'000LL);
  // Tracking lost at 6.1 s: said at once, with a stop frame.
  g.t_ns = 6'100'000'000LL;
  auto c = s.update(g, lost);
  ASSERT_TRUE(c.has_value());
  EXPECT_TRUE(c->paused);
  EXPECT_EQ(c->text, "tracking lost, scan slowly");
  EXPECT_EQ(c->haptic.motors, 0);
  EXPECT_EQ(c->haptic.duration_ms, 0);
  g.t_ns = 6'200'000'000LL;
  EXPECT_FALSE(s.update(g, lost).has_value());  // repeated only every period
  g.t_ns = 8'100'000'000LL;
  c = s.update(g, lost);
  ASSERT_TRUE(c.has_value());
  EXPECT_TRUE(c->paused);
  // Back: a newly found target is said at once.
  g.t_ns = 8'200'000'000LL;
  g.newly_found = true;
  c = s.update(g, ok);
  ASSERT_TRUE(c.has_value());
  EXPECT_FALSE(c->paused);
  EXPECT_EQ(c->text, "bowl found, 1.0 metres ahead, move right");
}

TEST(Speech, EspeakWritesWavFilesWhenAvailable) {
  if (!espeakAvailable()) {
    EXPECT_THROW(EspeakSpeech(EspeakOptions{}), rgbdvio::ConfigError);
    GTEST_SKIP() << "built without espeak-ng: the text log is the speech output";
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "wroma_test_speech_wav";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ostringstream os;
  TextLogSpeech log(os);
  EspeakOptions o;
  o.wav_dir = dir.string();
  EspeakSpeech speech(o, &log);
  speech.say(0, "bowl found, 1.2 metres ahead");
  speech.say(1, "move right");
  ASSERT_EQ(speech.wavFilesWritten(), 2);
  EXPECT_NE(os.str().find("move right"), std::string::npos);
  const auto wav = dir / "speech_0000.wav";
  std::ifstream f(wav, std::ios::binary);
  ASSERT_TRUE(f.good());
  char hdr[44];
  f.read(hdr, 44);
  EXPECT_EQ(std::string(hdr, 4), "RIFF");
  EXPECT_EQ(std::string(hdr + 8, 4), "WAVE");
  // A sentence of five words at 160 words per minute lasts well over half a second.
  const auto bytes = std::filesystem::file_size(wav);
  EXPECT_GT(bytes, 44u + static_cast<uintmax_t>(speech.sampleRate()));  // > 0.5 s of 16-bit mono
  EXPECT_THROW(EspeakSpeech{o}, rgbdvio::ConfigError);                  // one engine at a time
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace wroma
