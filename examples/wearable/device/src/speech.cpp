#include <wroma/speech.h>

#include <rgbdvio/error.h>

#include <cmath>
#include <cstdio>
#include <mutex>
#include <vector>

#ifdef WROMA_HAVE_ESPEAK_NG
#include <espeak-ng/speak_lib.h>
#endif

namespace wroma {

std::string metresText(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f metres", metres);
  return buf;
}

std::string guidanceSentence(const GuidanceOutput& g, const std::string& label) {
  std::string s;
  const bool far = !g.range_known;
  switch (g.kind) {
    case CommandKind::none:
      return "searching for the " + label + ", scan slowly";
    case CommandKind::reached:
      return label + " reached";
    case CommandKind::backward:
      s = "move backward";
      break;
    case CommandKind::walk_forward:
      s = "walk forward, target far away";
      break;
    case CommandKind::forward:
      s = "forward, " + metresText(g.distance_m);
      break;
    case CommandKind::lateral:
      s = std::string("move ") + toString(g.direction);
      if (far) s += ", target far away";
      break;
  }
  if (g.newly_found) {
    // The first sentence after detection says what and where, then the first move.
    const std::string where = far ? "far away" : metresText(g.distance_m) + " ahead";
    s = label + " found, " + where + (g.kind == CommandKind::walk_forward ? ", walk forward" : ", " + s);
  }
  if (g.target_uncertain) s += ", " + label + " position uncertain";
  return s;
}

TextLogSpeech::TextLogSpeech(const std::string& path) : file_(path), out_(&file_) {
  if (!file_) throw rgbdvio::DataError("TextLogSpeech: cannot write " + path);
}

void TextLogSpeech::say(int64_t t_ns, const std::string& text) {
  char stamp[32];
  std::snprintf(stamp, sizeof(stamp), "%.3f", t_ns * 1e-9);
  *out_ << stamp << '\t' << text << '\n';
  out_->flush();
}

void EspeakOptions::validate() const {
  if (voice.empty()) throw rgbdvio::ConfigError("EspeakOptions.voice: expected a voice name such as \"en\"");
  if (rate_wpm < 80 || rate_wpm > 450) {
    throw rgbdvio::ConfigError("EspeakOptions.rate_wpm: expected 80..450 words per minute, got " +
                               std::to_string(rate_wpm));
  }
}

#ifdef WROMA_HAVE_ESPEAK_NG

namespace {

std::mutex g_espeak_mutex;
bool g_espeak_in_use = false;
std::vector<short>* g_samples = nullptr;  // the callback's destination during one synthesis

int collectSamples(short* wav, int count, espeak_EVENT* /*events*/) {
  if (wav != nullptr && count > 0 && g_samples != nullptr) g_samples->insert(g_samples->end(), wav, wav + count);
  return 0;  // continue
}

void put16(std::FILE* f, uint16_t v) {
  const unsigned char b[2] = {static_cast<unsigned char>(v & 0xFF), static_cast<unsigned char>(v >> 8)};
  std::fwrite(b, 1, 2, f);
}
void put32(std::FILE* f, uint32_t v) {
  put16(f, static_cast<uint16_t>(v & 0xFFFF));
  put16(f, static_cast<uint16_t>(v >> 16));
}

/// RIFF/WAVE, PCM 16-bit mono.
void writeWav(const std::string& path, const std::vector<short>& samples, int rate) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw rgbdvio::DataError("EspeakSpeech: cannot write " + path);
  const uint32_t data_bytes = static_cast<uint32_t>(samples.size() * 2);
  std::fwrite("RIFF", 1, 4, f);
  put32(f, 36 + data_bytes);
  std::fwrite("WAVEfmt ", 1, 8, f);
  put32(f, 16);
  put16(f, 1);  // PCM
  put16(f, 1);  // mono
  put32(f, static_cast<uint32_t>(rate));
  put32(f, static_cast<uint32_t>(rate * 2));
  put16(f, 2);
  put16(f, 16);
  std::fwrite("data", 1, 4, f);
  put32(f, data_bytes);
  for (short s : samples) put16(f, static_cast<uint16_t>(s));
  const bool ok = std::fclose(f) == 0;
  if (!ok) throw rgbdvio::DataError("EspeakSpeech: error writing " + path);
}

}  // namespace

bool espeakAvailable() {
  return true;
}

EspeakSpeech::EspeakSpeech(const EspeakOptions& options, SpeechOutput* log) : options_(options), log_(log) {
  options_.validate();
  std::lock_guard<std::mutex> lock(g_espeak_mutex);
  if (g_espeak_in_use) throw rgbdvio::ConfigError("EspeakSpeech: espeak-ng is process-wide; one instance at a time");
  const espeak_AUDIO_OUTPUT mode = options_.wav_dir.empty() ? AUDIO_OUTPUT_SYNCH_PLAYBACK : AUDIO_OUTPUT_SYNCHRONOUS;
  sample_rate_ = espeak_Initialize(mode, 0, nullptr, 0);
  if (sample_rate_ <= 0) {
    throw rgbdvio::DataError(std::string("EspeakSpeech: espeak_Initialize failed (") +
                             (options_.wav_dir.empty() ? "no audio device?" : "voice data missing?") + ")");
  }
  if (espeak_SetVoiceByName(options_.voice.c_str()) != EE_OK) {
    espeak_Terminate();
    throw rgbdvio::ConfigError("EspeakOptions.voice: espeak-ng has no voice \"" + options_.voice + "\"");
  }
  espeak_SetParameter(espeakRATE, options_.rate_wpm, 0);
  espeak_SetSynthCallback(collectSamples);
  g_espeak_in_use = true;
}

EspeakSpeech::~EspeakSpeech() {
  std::lock_guard<std::mutex> lock(g_espeak_mutex);
  espeak_Terminate();
  g_espeak_in_use = false;
}

void EspeakSpeech::say(int64_t t_ns, const std::string& text) {
  if (log_ != nullptr) log_->say(t_ns, text);
  std::lock_guard<std::mutex> lock(g_espeak_mutex);
  std::vector<short> samples;
  g_samples = &samples;
  const espeak_ERROR err =
      espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr, nullptr);
  espeak_Synchronize();
  g_samples = nullptr;
  if (err != EE_OK) throw rgbdvio::DataError("EspeakSpeech: espeak_Synth failed for \"" + text + "\"");
  if (!options_.wav_dir.empty()) {
    char name[32];
    std::snprintf(name, sizeof(name), "/speech_%04d.wav", wav_count_);
    writeWav(options_.wav_dir + name, samples, sample_rate_);
    ++wav_count_;
  }
}

#else

bool espeakAvailable() {
  return false;
}

EspeakSpeech::EspeakSpeech(const EspeakOptions& options, SpeechOutput* log) : options_(options), log_(log) {
  options_.validate();
  throw rgbdvio::ConfigError("EspeakSpeech: this build has no espeak-ng (install libespeak-ng-dev and re-run cmake)");
}

EspeakSpeech::~EspeakSpeech() = default;

void EspeakSpeech::say(int64_t t_ns, const std::string& text) {
  if (log_ != nullptr) log_->say(t_ns, text);
}

#endif

}  // namespace wroma
