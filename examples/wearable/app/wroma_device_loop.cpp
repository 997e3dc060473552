// wroma_device_loop: the W-ROMA device chain on a recorded or simulated sequence (paper Fig. 2):
// rgbdvio::Estimator pose → detection → guidance (cases I-III, eight sectors) → safety gate →
// a command every 2 s as a haptic frame (to the Bluno Nano over a serial port, or a virtual
// haptic unit in-process) and a sentence (espeak-ng or a text log). Writes a timeline of the
// commands (CSV and JSON), a per-frame log and overlay PNGs.
#include <wroma/byte_transport.h>
#include <wroma/command_scheduler.h>
#include <wroma/guidance.h>
#include <wroma/haptic_link.h>
#include <wroma/replay_detector.h>
#include <wroma/safety.h>
#include <wroma/simulated_detector.h>
#include <wroma/speech.h>

#if defined(WROMA_HAVE_NANODET) && __has_include(<wroma/nanodet_detector.h>)
#include <wroma/nanodet_detector.h>
#define WROMA_APP_NANODET 1
#endif

#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/io/dataset_factory.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Args {
  std::string dataset;
  std::string out = "wroma_out";
  std::string detector = "nanodet";
  std::string replay_file;
  std::string model;
  bool has_target = false;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double target_ahead_m = 0.0;  // 0: on the surface seen at the image centre
  double target_at_s = 3.0;
  std::string label = "bowl";
  int class_id = 45;
  std::string speech = "text";  // text | wav | play
  std::string serial;
  int baud = 115200;
  int overlay_every = 15;
  long max_frames = -1;
  double period_s = 2.0;
  int detect_every = 1;
  std::string record_detections;
  uint64_t seed = 1;
  bool quiet = false;
};

void usage() {
  std::cout
      << "wroma_device_loop: the W-ROMA device loop (pose, detection, guidance, haptics, speech) on a dataset.\n\n"
         "Usage: wroma_device_loop --dataset DIR [options]\n\n"
         "  --dataset DIR          a dataset rgbdvio::openDataset() reads (rgbdvio_sim output, EuRoC-style,\n"
         "                         TUM RGB-D with --config, ROS bag)\n"
         "  --out DIR              output folder (default wroma_out): timeline.csv, timeline.json, frames.csv,\n"
         "                         speech.txt, overlays/*.png, speech/*.wav\n"
         "  --detector KIND        nanodet (default) | replay FILE | simulated\n"
         "  --model FILE           NanoDet ONNX (default: $WROMA_MODEL_DIR/nanodet.onnx)\n"
         "  --target X,Y,Z         simulated: the object's centre in the ground-truth world frame; default:\n"
         "                         on the surface at the image centre at --target-at seconds (default 3)\n"
         "  --target-ahead M       instead: M metres along the optical axis at that time\n"
         "  --target-at S          (default 3.0)\n"
         "  --label NAME           target class name (default bowl)   --class-id N   COCO index (default 45)\n"
         "  --speech MODE          text (default: speech.txt only) | wav (espeak-ng WAV per sentence) | play\n"
         "  --serial PATH          send haptic frames to a serial port (/dev/rfcomm0, /dev/ttyUSB0); default:\n"
         "                         an in-process virtual haptic unit   --baud N (default 115200)\n"
         "  --period S             seconds between commands (default 2)\n"
         "  --detect-every N       the detector and the guidance on every N-th frame (default 1; the\n"
         "                         closed-loop trial runs them on every 3rd of the 30 Hz frames)\n"
         "  --overlay-every N      write every N-th frame as an overlay PNG, plus every command frame (0: none)\n"
         "  --max-frames N         stop after N frames\n"
         "  --record-detections F  write the detections in the replay CSV format\n"
         "  --seed N               simulated detector seed (default 1)\n"
         "  --quiet                no progress on stderr\n";
}

Eigen::Vector3d parseVec3(const std::string& s) {
  Eigen::Vector3d v;
  char c1 = 0, c2 = 0;
  std::istringstream is(s);
  if (!(is >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',') {
    throw rgbdvio::ConfigError("--target: expected X,Y,Z, got \"" + s + "\"");
  }
  return v;
}

Args parseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw rgbdvio::ConfigError(k + " needs a value");
      return argv[++i];
    };
    if (k == "--help" || k == "-h") {
      usage();
      std::exit(0);
    } else if (k == "--dataset") {
      a.dataset = value();
    } else if (k == "--out") {
      a.out = value();
    } else if (k == "--detector") {
      a.detector = value();
      if (a.detector == "replay") a.replay_file = value();
      if (a.detector != "nanodet" && a.detector != "replay" && a.detector != "simulated") {
        throw rgbdvio::ConfigError("--detector: expected nanodet, replay FILE or simulated, got " + a.detector);
      }
    } else if (k == "--model") {
      a.model = value();
    } else if (k == "--target") {
      a.target = parseVec3(value());
      a.has_target = true;
    } else if (k == "--target-ahead") {
      a.target_ahead_m = std::stod(value());
    } else if (k == "--target-at") {
      a.target_at_s = std::stod(value());
    } else if (k == "--label") {
      a.label = value();
    } else if (k == "--class-id") {
      a.class_id = std::stoi(value());
    } else if (k == "--speech") {
      a.speech = value();
      if (a.speech != "text" && a.speech != "wav" && a.speech != "play") {
        throw rgbdvio::ConfigError("--speech: expected text, wav or play");
      }
    } else if (k == "--serial") {
      a.serial = value();
    } else if (k == "--baud") {
      a.baud = std::stoi(value());
    } else if (k == "--period") {
      a.period_s = std::stod(value());
    } else if (k == "--detect-every") {
      a.detect_every = std::stoi(value());
      if (a.detect_every < 1) throw rgbdvio::ConfigError("--detect-every: expected >= 1");
    } else if (k == "--overlay-every") {
      a.overlay_every = std::stoi(value());
    } else if (k == "--max-frames") {
      a.max_frames = std::stol(value());
    } else if (k == "--record-detections") {
      a.record_detections = value();
    } else if (k == "--seed") {
      a.seed = std::stoull(value());
    } else if (k == "--quiet") {
      a.quiet = true;
    } else {
      throw rgbdvio::ConfigError("unknown argument " + k + " (see --help)");
    }
  }
  if (a.dataset.empty()) throw rgbdvio::ConfigError("--dataset DIR is required (see --help)");
  return a;
}

std::string hex(const wroma::HapticFrameBytes& b) {
  std::ostringstream os;
  for (size_t i = 0; i < b.size(); ++i)
    os << (i ? " " : "") << std::hex << std::setw(2) << std::setfill('0') << int(b[i]);
  return os.str();
}

std::string jsonEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

std::string fmt(double v, int prec = 3) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v;
  return os.str();
}

/// The object's world point for the simulated detector: given, or on the scene surface the
/// camera looks at at time `at_s` (the median depth around the image centre, so the depth
/// patch of the simulated box measures about the object's range), or `ahead` metres along the
/// optical axis when that frame has no usable depth there.
Eigen::Vector3d simulatedTargetPoint(const Args& a, const rgbdvio::Trajectory& gt, const rgbdvio::Transform& T_b_c,
                                     const rgbdvio::PinholeCamera& camera, const wroma::GuidanceOptions& go) {
  if (a.has_target) return a.target;
  const int64_t t = gt.front().t_ns + static_cast<int64_t>(a.target_at_s * 1e9);
  const auto lookup = wroma::SimulatedDetector::fromTrajectory(gt);
  double ahead = a.target_ahead_m;
  int64_t t_frame = t;
  if (a.target_ahead_m <= 0.0) {
    ahead = 2.0;
    auto reader = rgbdvio::openDataset(a.dataset);
    rgbdvio::SensorEvent ev;
    while (reader->next(&ev)) {
      if (ev.kind != rgbdvio::SensorEvent::Kind::frame || ev.frame.t_ns < t) continue;
      const wroma::DepthPatchResult d = wroma::depthPatchMedian(ev.frame.depth, {camera.cx(), camera.cy()}, go);
      if (d.valid) ahead = d.depth_m;
      t_frame = ev.frame.t_ns;
      break;
    }
  }
  const auto T_w_b = lookup(t_frame);
  if (!T_w_b) throw rgbdvio::ConfigError("--target-at: outside the ground truth");
  return (*T_w_b * T_b_c) * Eigen::Vector3d(0.0, 0.0, ahead);
}

void drawOverlay(const std::string& path, const cv::Mat& image, const rgbdvio::PinholeCamera& camera,
                 const wroma::GuidanceOptions& go, const wroma::GuidanceOutput& g, const std::string& status,
                 const std::string& command) {
  cv::Mat img;
  if (image.channels() == 1) {
    cv::cvtColor(image, img, cv::COLOR_GRAY2BGR);
  } else {
    img = image.clone();
  }
  const cv::Point centre(img.cols / 2, img.rows / 2);
  cv::drawMarker(img, centre, cv::Scalar(255, 255, 255), cv::MARKER_CROSS, 20, 1);  // O_H
  if (g.detected) {
    cv::rectangle(img, g.box, cv::Scalar(0, 255, 0), 2);
    const cv::Point2f c = (g.box.tl() + g.box.br()) * 0.5f;
    const int h = go.patch_half_size_px;
    cv::rectangle(img, cv::Rect(cv::Point(int(c.x) - h, int(c.y) - h), cv::Size(2 * h + 1, 2 * h + 1)),
                  g.depth.valid ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 1);
  }
  if (g.target_case != wroma::TargetCase::none && g.range_known) {
    const Eigen::Vector3d p_c = go.T_h_c.inverse() * g.p_h;
    if (p_c.z() > 0.05) {
      const Eigen::Vector2d uv = camera.project(p_c);
      cv::circle(img, cv::Point(int(uv.x()), int(uv.y())), 6, cv::Scalar(0, 200, 0), cv::FILLED);
    }
  }
  const std::string line1 = "status " + status + "  case " + wroma::toString(g.target_case) +
                            (g.range_known ? "  Z_h " + fmt(g.distance_m, 2) + " m" : "");
  cv::rectangle(img, cv::Rect(0, 0, img.cols, 44), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(img, line1, cv::Point(6, 17), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1);
  cv::putText(img, command, cv::Point(6, 37), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 255, 255), 1);
  if (!cv::imwrite(path, img)) throw rgbdvio::DataError("cannot write " + path);
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  try {
    args = parseArgs(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "wroma_device_loop: " << e.what() << "\n";
    return 2;
  }
  try {
    std::unique_ptr<rgbdvio::DatasetReader> reader = rgbdvio::openDataset(args.dataset);
    const rgbdvio::SensorCalibration* cal = reader->calibration();
    if (cal == nullptr) throw rgbdvio::ConfigError(args.dataset + ": the dataset carries no calibration");

    const rgbdvio::EstimatorOptions eo = rgbdvio::EstimatorOptions::fromCalibration(*cal);
    rgbdvio::Estimator estimator(cal->camera, cal->T_b_c, eo);

    wroma::GuidanceOptions go;
    go.target_class_id = args.class_id;
    go.target_label = args.label;
    go.min_depth_m = cal->depth.min_depth_m;
    go.max_depth_m = cal->depth.max_depth_m;

    // Detector.
    std::unique_ptr<wroma::Detector> detector;
    if (args.detector == "replay") {
      detector = std::make_unique<wroma::ReplayDetector>(args.replay_file);
    } else if (args.detector == "simulated") {
      const std::optional<rgbdvio::Trajectory> gt = reader->groundTruth();
      if (!gt || gt->empty()) throw rgbdvio::ConfigError("--detector simulated needs a dataset with ground truth");
      wroma::SimulatedDetectorOptions so;
      so.target.p_w = simulatedTargetPoint(args, *gt, cal->T_b_c, cal->camera, go);
      so.target.class_id = args.class_id;
      so.target.label = args.label;
      so.seed = args.seed;
      if (!args.quiet) {
        std::cerr << "wroma_device_loop: simulated " << args.label << " at (" << so.target.p_w.transpose()
                  << ") in the ground-truth frame\n";
      }
      detector = std::make_unique<wroma::SimulatedDetector>(cal->camera, cal->T_b_c, so,
                                                            wroma::SimulatedDetector::fromTrajectory(*gt));
    } else {
#ifdef WROMA_APP_NANODET
      wroma::NanoDetOptions no;
      no.model_path = args.model;
      no.class_filter = {args.class_id};
      detector = std::make_unique<wroma::NanoDetDetector>(no);
#else
      throw rgbdvio::ConfigError("this build has no NanoDet detector; use --detector simulated or replay FILE");
#endif
    }

    wroma::Guidance guidance(cal->camera, cal->T_b_c, go);
    wroma::SafetyMonitor safety;
    wroma::PoseUncertaintyModel pose_sigma;
    wroma::SchedulerOptions sched_o;
    sched_o.period_s = args.period_s;
    sched_o.label = args.label;
    wroma::CommandScheduler scheduler(sched_o);

    fs::create_directories(args.out);
    if (args.overlay_every > 0) fs::create_directories(fs::path(args.out) / "overlays");
    wroma::TextLogSpeech speech_log((fs::path(args.out) / "speech.txt").string());
    std::unique_ptr<wroma::EspeakSpeech> espeak;
    if (args.speech != "text") {
      wroma::EspeakOptions eso;
      if (args.speech == "wav") {
        eso.wav_dir = (fs::path(args.out) / "speech").string();
        fs::create_directories(eso.wav_dir);
      }
      espeak = std::make_unique<wroma::EspeakSpeech>(eso, &speech_log);
    }
    wroma::SpeechOutput& speech = espeak ? static_cast<wroma::SpeechOutput&>(*espeak) : speech_log;

    std::unique_ptr<wroma::ByteTransport> wire;
    std::unique_ptr<wroma::VirtualHapticDevice> virtual_unit;
    if (!args.serial.empty()) {
      wire = std::make_unique<wroma::SerialPort>(args.serial, args.baud);
    } else {
      wire = std::make_unique<wroma::InProcessLoopback>();
      virtual_unit = std::make_unique<wroma::VirtualHapticDevice>(*wire);
    }
    wroma::HapticLink haptics(*wire);

    std::ofstream timeline(fs::path(args.out) / "timeline.csv");
    std::ofstream frames_log(fs::path(args.out) / "frames.csv");
    std::ofstream json(fs::path(args.out) / "timeline.json");
    if (!timeline || !frames_log || !json) throw rgbdvio::DataError("cannot write into " + args.out);
    timeline << "t_s,status,case,kind,direction,range_known,distance_m,x_h,y_h,z_h,target_sigma_m,uncertain,paused,"
                "motors,duration_ms,frame_bytes,device_motors,text\n";
    frames_log << "t_s,status,pose_sigma_m,guidance_allowed,case,detected,box_x,box_y,box_w,box_h,depth_valid,"
                  "depth_points,depth_beyond_range,depth_m\n";
    json << "{\n  \"dataset\": \"" << jsonEscape(args.dataset) << "\",\n  \"detector\": \"" << detector->name()
         << "\",\n  \"label\": \"" << jsonEscape(args.label) << "\",\n  \"commands\": [";
    std::ofstream record;
    if (!args.record_detections.empty()) {
      record.open(args.record_detections);
      if (!record) throw rgbdvio::DataError("cannot write " + args.record_detections);
      wroma::writeDetectionsCsvHeader(record);
    }

    long frames = 0;
    int commands = 0;
    // Wall time per part of the device (one frame at a time, as on the phone) and the latency
    // from a frame's arrival to its command.
    // CPU time of the process, so that the figures do not depend on what else the machine runs
    // (on one core with one thread, as `taskset -c 0`, it is the device's own time).
    struct CpuClock {
      static double now() {
        timespec ts{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
        return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
      }
    };
    const auto ms = [](double a) { return CpuClock::now() - a; };
    double frontend_ms = 0.0, window_ms = 0.0, detector_ms = 0.0, guidance_ms = 0.0;
    std::vector<double> latency_ms;
    int64_t t0 = -1;
    bool had_pose = false;
    std::string last_command = "";
    rgbdvio::SensorEvent ev;
    while (reader->next(&ev)) {
      if (ev.kind == rgbdvio::SensorEvent::Kind::imu) {
        estimator.addImu(ev.imu);
        continue;
      }
      if (args.max_frames >= 0 && frames >= args.max_frames) break;
      const rgbdvio::RgbdFrame& frame = ev.frame;
      if (t0 < 0) t0 = frame.t_ns;
      const double t_s = (frame.t_ns - t0) * 1e-9;
      const double t_in = CpuClock::now();
      const rgbdvio::EstimatorResult r = estimator.addFrame(frame);
      const double est_ms = ms(t_in);
      // The estimator's own (wall) timing splits its CPU time into front end and the rest.
      const double front_share =
          r.timing.total_ms > 0.0 ? std::min(1.0, r.timing.frontend_ms / r.timing.total_ms) : 1.0;
      frontend_ms += front_share * est_ms;
      window_ms += (1.0 - front_share) * est_ms;
      ++frames;

      // A reset starts a new world frame: a remembered target would be wrong in it.
      if (had_pose && !r.has_pose) guidance.forget();
      had_pose = r.has_pose;

      // The detector and the guidance on every detect_every-th frame (the estimator on all).
      if ((frames - 1) % args.detect_every != 0) continue;
      cv::Mat bgr = frame.image;
      if (bgr.channels() == 1) cv::cvtColor(frame.image, bgr, cv::COLOR_GRAY2BGR);
      const double t_det = CpuClock::now();
      const std::vector<wroma::Detection> dets = detector->detect(bgr, frame.t_ns);
      detector_ms += ms(t_det);
      if (record.is_open()) wroma::writeDetectionsCsv(record, frame.t_ns, dets);

      const double t_guid = CpuClock::now();
      const double sigma = pose_sigma.update(frame.t_ns, r.status);
      const wroma::SafetyState s = safety.update(frame.t_ns, r.status, sigma);
      wroma::GuidanceOutput g;
      g.t_ns = frame.t_ns;
      if (r.has_pose) g = guidance.update(frame.t_ns, r.state.T_w_b(), dets, frame.depth);

      frames_log << fmt(t_s) << ',' << rgbdvio::toString(r.status) << ',' << fmt(sigma, 4) << ',' << s.guidance_allowed
                 << ',' << wroma::toString(g.target_case) << ',' << g.detected << ',' << fmt(g.box.x, 1) << ','
                 << fmt(g.box.y, 1) << ',' << fmt(g.box.width, 1) << ',' << fmt(g.box.height, 1) << ',' << g.depth.valid
                 << ',' << g.depth.valid_points << ',' << g.depth.beyond_range << ',' << fmt(g.depth.depth_m) << '\n';

      const uint32_t now_ms = static_cast<uint32_t>((frame.t_ns - t0) / 1'000'000);
      bool command_frame = false;
      const auto c = scheduler.update(g, s);
      guidance_ms += ms(t_guid);
      if (c) {
        command_frame = true;
        std::string bytes;
        const double t_send = CpuClock::now();
        if (c->has_haptic) bytes = hex(haptics.send(c->haptic));
        if (virtual_unit) virtual_unit->poll(now_ms);
        guidance_ms += ms(t_send);
        latency_ms.push_back(ms(t_in));
        const int device_motors = virtual_unit ? virtual_unit->motorsAt(now_ms) : -1;
        speech.say(frame.t_ns - t0, c->text);
        last_command = c->text;
        const auto& cg = c->guidance;
        const bool lateral = cg.kind == wroma::CommandKind::lateral;
        timeline << fmt(t_s) << ',' << rgbdvio::toString(r.status) << ',' << wroma::toString(cg.target_case) << ','
                 << (c->paused ? "paused" : wroma::toString(cg.kind)) << ','
                 << (lateral && !c->paused ? wroma::toString(cg.direction) : "") << ',' << cg.range_known << ','
                 << fmt(cg.distance_m) << ',' << fmt(cg.p_h.x()) << ',' << fmt(cg.p_h.y()) << ',' << fmt(cg.p_h.z())
                 << ',' << fmt(cg.target_sigma_m) << ',' << cg.target_uncertain << ',' << c->paused << ','
                 << wroma::motorMaskToString(c->haptic.motors) << ',' << c->haptic.duration_ms << ',' << bytes << ','
                 << device_motors << ",\"" << c->text << "\"\n";
        json << (commands ? "," : "") << "\n    {\"t_s\": " << fmt(t_s) << ", \"status\": \""
             << rgbdvio::toString(r.status) << "\", \"case\": \"" << wroma::toString(cg.target_case)
             << "\", \"kind\": \"" << (c->paused ? "paused" : wroma::toString(cg.kind)) << "\", \"direction\": \""
             << (lateral && !c->paused ? wroma::toString(cg.direction) : "")
             << "\", \"distance_m\": " << (cg.range_known ? fmt(cg.distance_m) : "null")
             << ", \"uncertain\": " << (cg.target_uncertain ? "true" : "false") << ", \"motors\": \""
             << wroma::motorMaskToString(c->haptic.motors) << "\", \"frame\": \"" << bytes << "\", \"text\": \""
             << jsonEscape(c->text) << "\"}";
        ++commands;
      }
      if (args.overlay_every > 0 && (command_frame || frames % args.overlay_every == 0)) {
        char name[64];
        std::snprintf(name, sizeof(name), "frame_%06ld.png", frames);
        drawOverlay((fs::path(args.out) / "overlays" / name).string(), frame.image, cal->camera, go, g,
                    rgbdvio::toString(r.status), last_command);
      }
      if (!args.quiet && frames % 100 == 0) {
        std::cerr << "wroma_device_loop: " << frames << " frames, " << commands << " commands, t = " << fmt(t_s, 1)
                  << " s\n";
      }
    }
    double latency_mean = 0.0;
    for (double x : latency_ms) latency_mean += x;
    if (!latency_ms.empty()) latency_mean /= static_cast<double>(latency_ms.size());
    std::vector<double> sorted = latency_ms;
    std::sort(sorted.begin(), sorted.end());
    const double latency_p99 =
        sorted.empty() ? 0.0 : sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.99 * sorted.size()))];
    const double device_ms = frontend_ms + window_ms + detector_ms + guidance_ms;
    const double n = static_cast<double>(std::max(1L, frames));
    json << "\n  ],\n  \"timing\": {\"frontend_ms_per_frame\": " << fmt(frontend_ms / n)
         << ", \"window_ms_per_frame\": " << fmt(window_ms / n)
         << ", \"detector_ms_per_frame\": " << fmt(detector_ms / n)
         << ", \"guidance_ms_per_frame\": " << fmt(guidance_ms / n) << ", \"latency_mean_ms\": " << fmt(latency_mean)
         << ", \"latency_p99_ms\": " << fmt(latency_p99) << ", \"commands\": " << latency_ms.size() << "}";
    json << ",\n  \"frames\": " << frames << ",\n  \"haptic_frames_sent\": " << haptics.framesSent();
    if (virtual_unit) json << ",\n  \"haptic_frames_accepted\": " << virtual_unit->framesAccepted();
    json << "\n}\n";
    if (!args.quiet) {
      std::cerr << "wroma_device_loop: " << frames << " frames, " << commands << " commands, " << haptics.framesSent()
                << " haptic frames; wrote " << args.out << "\n";
      if (device_ms > 0.0) {
        std::fprintf(stderr,
                     "wroma_device_loop: per frame front end %.1f ms, window %.1f ms, detector %.1f ms, guidance "
                     "%.2f ms (shares %.0f/%.0f/%.0f/%.1f%%); frame -> command latency mean %.1f ms, p99 %.1f ms\n",
                     frontend_ms / n, window_ms / n, detector_ms / n, guidance_ms / n, 100 * frontend_ms / device_ms,
                     100 * window_ms / device_ms, 100 * detector_ms / device_ms, 100 * guidance_ms / device_ms,
                     latency_mean, latency_p99);
      }
    }
  } catch (const rgbdvio::ConfigError& e) {
    std::cerr << "wroma_device_loop: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "wroma_device_loop: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
