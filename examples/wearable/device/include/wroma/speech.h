// The speech interface (paper section III: a Bluetooth headset): the sentences the device says
// for each guidance result, and outputs that speak them through espeak-ng (to WAV files or the
// sound card) or write them to a text log when speech is off or espeak-ng is not built in.
#pragma once

#include <wroma/guidance.h>
#include <wroma/safety.h>

#include <cstdint>
#include <fstream>
#include <memory>
#include <ostream>
#include <string>

namespace wroma {

/// "bowl found, 1.2 metres ahead", "move right", "walk forward, target far away", ...
std::string guidanceSentence(const GuidanceOutput& guidance, const std::string& label);
/// "1.2 metres" (one decimal).
std::string metresText(double metres);

class SpeechOutput {
 public:
  virtual ~SpeechOutput() = default;
  /// Speaks (or logs) `text` for the event at `t_ns`.
  virtual void say(int64_t t_ns, const std::string& text) = 0;
  virtual std::string name() const = 0;
};

/// One line per sentence: seconds with millisecond precision, a tab, the text.
class TextLogSpeech : public SpeechOutput {
 public:
  explicit TextLogSpeech(std::ostream& out) : out_(&out) {}
  /// Throws rgbdvio::DataError when `path` cannot be written.
  explicit TextLogSpeech(const std::string& path);
  void say(int64_t t_ns, const std::string& text) override;
  std::string name() const override { return "text-log"; }

 private:
  std::ofstream file_;
  std::ostream* out_;
};

struct EspeakOptions {
  std::string voice = "en";
  int rate_wpm = 160;  ///< espeak-ng accepts 80..450
  /// Non-empty: each sentence goes to `<wav_dir>/speech_NNNN.wav` (16-bit mono). Empty: play
  /// on the default sound device (the paired headset).
  std::string wav_dir;
  void validate() const;
};

/// True when this build links espeak-ng.
bool espeakAvailable();

/// Speech through espeak-ng; also logs every sentence to `log` (may be null). espeak-ng is a
/// process-wide engine: one EspeakSpeech at a time. Throws rgbdvio::ConfigError when espeak-ng
/// is not built in, rgbdvio::DataError when it cannot start (no voice data, no audio device).
class EspeakSpeech : public SpeechOutput {
 public:
  explicit EspeakSpeech(const EspeakOptions& options, SpeechOutput* log = nullptr);
  ~EspeakSpeech() override;
  EspeakSpeech(const EspeakSpeech&) = delete;
  EspeakSpeech& operator=(const EspeakSpeech&) = delete;
  void say(int64_t t_ns, const std::string& text) override;
  std::string name() const override { return "espeak-ng"; }
  /// Files written so far (WAV mode).
  int wavFilesWritten() const { return wav_count_; }
  int sampleRate() const { return sample_rate_; }

 private:
  EspeakOptions options_;
  SpeechOutput* log_;
  int sample_rate_ = 0;
  int wav_count_ = 0;
};

}  // namespace wroma
