// rgbdvio_ros_node: the estimator as a ROS1 node for VINS-RGBD users. It reads their VINS-style
// YAML (topics, output_path, intrinsics, extrinsics, noise), subscribes to colour (Image or
// CompressedImage), depth (16UC1 mm or 32FC1 m) and IMU, and publishes odometry, path, TF,
// the window's landmarks and a per-frame diagnostic; it writes VINS-RGBD's result CSV.
// Thin: the ROS wiring around rgbdvio::Estimator, linking only the public library.
#include "frame_synchronizer.h"

#include <rgbdvio/error.h>
#include <rgbdvio/estimator/estimator.h>
#include <rgbdvio/estimator/option_registry.h>
#include <rgbdvio/io/calibration.h>
#include <rgbdvio/io/image_message.h>
#include <rgbdvio/io/trajectory_io.h>
#include <rgbdvio/io/vins_ros_config.h>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_ros/transform_broadcaster.h>

#include <opencv2/core/utility.hpp>

#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kExitBadInput = 2;

/// One image message of either transport.
struct ImageMessage {
  sensor_msgs::ImageConstPtr raw;
  sensor_msgs::CompressedImageConstPtr compressed;
};

using Synchronizer = rgbdvio_ros::FrameSynchronizer<ImageMessage, ImageMessage>;

/// A frame with its images decoded (or why they could not be).
struct DecodedFrame {
  int64_t t_ns = 0;
  Clock::time_point arrival;
  std::vector<rgbdvio::ImuSample> imu;
  cv::Mat image, depth;
  std::string image_error, depth_error;
  bool had_depth = false;
};

/// Decoded frames waiting for the estimator: a hand-over between two threads, not a buffer.
constexpr size_t kDecodedCapacity = 2;

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// image_transport's naming: a topic ending in /compressed (or /compressedDepth) carries
/// sensor_msgs/CompressedImage.
bool isCompressedTopic(const std::string& topic) {
  return endsWith(topic, "/compressed") || endsWith(topic, "/compressedDepth");
}

int64_t stampNs(const ros::Time& t) {
  return static_cast<int64_t>(t.toNSec());
}

ros::Time rosTime(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(std::max<int64_t>(t_ns, 0)));
  return t;
}

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string fmt(double v, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

template <typename T>
T param(const ros::NodeHandle& nh, const std::string& name, const T& fallback) {
  T value = fallback;
  nh.param<T>(name, value, fallback);
  return value;
}

/// A string parameter that overrides the YAML's value when set and not empty.
std::string overrideOf(const ros::NodeHandle& nh, const std::string& name, const std::string& yaml_value) {
  const std::string value = param<std::string>(nh, name, "");
  return value.empty() ? yaml_value : value;
}

class RgbdvioNode {
 public:
  RgbdvioNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    const std::string config = param<std::string>(pnh, "config_file", "");
    if (config.empty()) {
      throw rgbdvio::ConfigError("parameter ~config_file is not set: give the VINS-style YAML (_config_file:=FILE)");
    }
    const rgbdvio::SensorCalibration cal = rgbdvio::loadVinsConfig(config);
    const rgbdvio::VinsRosConfig ros_cfg = rgbdvio::loadVinsRosConfig(config);
    camera_width_ = cal.camera.width();
    camera_height_ = cal.camera.height();
    depth_scale_ = cal.depth.depth_scale;
    // The VCU-RVI convention: accelerometer in g with the sign inverted (imu_accel_unit in the
    // YAML, or the parameter) is multiplied by −9.8 as the authors' configs do.
    accel_scale_ = param<bool>(pnh, "accel_in_inverted_g", false) ? -9.8 : cal.accel_scale;

    image_topic_ = overrideOf(pnh, "image_topic", ros_cfg.image_topic);
    depth_topic_ = overrideOf(pnh, "depth_topic", ros_cfg.depth_topic);
    imu_topic_ = overrideOf(pnh, "imu_topic", ros_cfg.imu_topic);
    if (param<bool>(pnh, "no_depth_topic", false)) depth_topic_.clear();
    if (image_topic_.empty() || imu_topic_.empty()) {
      throw rgbdvio::ConfigError(
          config + ": image_topic and imu_topic must be set (in the YAML or as ~image_topic, ~imu_topic)");
    }
    world_frame_ = param<std::string>(pnh, "world_frame", "world");
    body_frame_ = param<std::string>(pnh, "body_frame", "body");
    path_max_poses_ = static_cast<size_t>(std::max(1, param<int>(pnh, "path_max_poses", 10000)));
    stats_file_ = param<std::string>(pnh, "stats_file", "");

    rgbdvio_ros::FrameSynchronizerOptions sync;
    sync.max_association_ns = std::llround(1e9 * param<double>(pnh, "depth_association_s", 0.005));
    sync.depth_wait_ns = std::llround(1e9 * param<double>(pnh, "depth_wait_s", 0.5));
    const int queue_size = param<int>(pnh, "queue_size", 30);
    if (queue_size < 1)
      throw rgbdvio::ConfigError("parameter ~queue_size must be at least 1, got " + std::to_string(queue_size));
    sync.queue_size = static_cast<size_t>(queue_size);
    sync.use_depth = !depth_topic_.empty();
    try {
      sync_ = std::make_unique<Synchronizer>(sync);
    } catch (const std::invalid_argument& e) {
      throw rgbdvio::ConfigError(std::string("synchronizer parameters: ") + e.what());
    }

    // The options rgbdvio_run takes with the same flags, so both give the same trajectory.
    rgbdvio::EstimatorOptions options = rgbdvio::EstimatorOptions::fromCalibration(cal);
    options.mode = rgbdvio::parseEstimatorMode(param<std::string>(pnh, "mode", "rgbdvio"));
    options.estimate_td = param<bool>(pnh, "estimate_td", options.estimate_td);
    options.estimate_extrinsic = param<bool>(pnh, "estimate_extrinsic", options.estimate_extrinsic);
    options.estimate_depth_scale = param<bool>(pnh, "estimate_depth_scale", options.estimate_depth_scale);
    options.num_threads = param<int>(pnh, "threads", 1);
    const std::string options_file = param<std::string>(pnh, "estimator_options", "");
    if (!options_file.empty()) rgbdvio::loadEstimatorOptions(options_file, &options);
    options.validate();
    estimator_ = std::make_unique<rgbdvio::Estimator>(cal.camera, cal.T_b_c, options);

    const std::string output_path = overrideOf(pnh, "output_path", ros_cfg.output_path);
    if (!output_path.empty()) {
      csv_path_ = rgbdvio::vinsResultCsvPath(output_path);
      csv_.open(csv_path_, std::ios::out | std::ios::trunc);  // as VINS-RGBD: a new file per run
      if (!csv_)
        throw rgbdvio::DataError(csv_path_ + ": cannot write the result CSV (output_path " + output_path + ")");
    }

    odom_pub_ = pnh.advertise<nav_msgs::Odometry>("odometry", 100);
    path_pub_ = pnh.advertise<nav_msgs::Path>("path", 10);
    cloud_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("point_cloud", 10);
    diag_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 100);
    tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    path_.header.frame_id = world_frame_;

    // Deep transport queues: the callbacks only store the message, the bounded queue of the
    // synchronizer decides what is dropped (and counts it).
    const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
    imu_sub_ = nh.subscribe(imu_topic_, 2000, &RgbdvioNode::onImu, this, hints);
    if (isCompressedTopic(image_topic_)) {
      colour_sub_ = nh.subscribe(image_topic_, 100, &RgbdvioNode::onColourCompressed, this, hints);
    } else {
      colour_sub_ = nh.subscribe(image_topic_, 100, &RgbdvioNode::onColourRaw, this, hints);
    }
    if (!depth_topic_.empty()) {
      if (isCompressedTopic(depth_topic_)) {
        depth_sub_ = nh.subscribe(depth_topic_, 100, &RgbdvioNode::onDepthCompressed, this, hints);
      } else {
        depth_sub_ = nh.subscribe(depth_topic_, 100, &RgbdvioNode::onDepthRaw, this, hints);
      }
    }
    decoder_ = std::thread([this] { decode(); });
    worker_ = std::thread([this] { work(); });
    ROS_INFO_STREAM("rgbdvio_ros_node: ready; colour "
                    << image_topic_ << (isCompressedTopic(image_topic_) ? " (compressed)" : "") << ", depth "
                    << (depth_topic_.empty() ? "none" : depth_topic_) << ", IMU " << imu_topic_ << " (accelerometer x "
                    << accel_scale_ << "), calibration " << config << ", result CSV "
                    << (csv_path_.empty() ? "none" : csv_path_) << ", queue " << queue_size << " frames");
  }

  ~RgbdvioNode() { stop(); }

  /// After ros::spin(): the frames still waiting are processed, then the summary is printed.
  void stop() {
    if (!worker_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      sync_->flush();
      stopping_ = true;
    }
    ready_cv_.notify_all();
    decoder_.join();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      decoder_done_ = true;
    }
    decoded_cv_.notify_all();
    worker_.join();
    if (csv_.is_open()) csv_.close();
    printSummary();
  }

 private:
  // ---- input (the spinner's thread) ----
  void onImu(const sensor_msgs::ImuConstPtr& m) {
    rgbdvio::ImuSample s;
    s.t_ns = stampNs(m->header.stamp);
    s.gyro = Eigen::Vector3d(m->angular_velocity.x, m->angular_velocity.y, m->angular_velocity.z);
    s.accel = Eigen::Vector3d(m->linear_acceleration.x, m->linear_acceleration.y, m->linear_acceleration.z);
    s.accel *= accel_scale_;
    std::lock_guard<std::mutex> lock(mutex_);
    sync_->addImu(s);
    notifyIfReady();
  }
  // The callbacks only store the message: decoding is the decoder thread's.
  void onColourRaw(const sensor_msgs::ImageConstPtr& m) {
    addColour(stampNs(m->header.stamp), ImageMessage{m, nullptr});
  }
  void onColourCompressed(const sensor_msgs::CompressedImageConstPtr& m) {
    addColour(stampNs(m->header.stamp), ImageMessage{nullptr, m});
  }
  void onDepthRaw(const sensor_msgs::ImageConstPtr& m) { addDepth(stampNs(m->header.stamp), ImageMessage{m, nullptr}); }
  void onDepthCompressed(const sensor_msgs::CompressedImageConstPtr& m) {
    addDepth(stampNs(m->header.stamp), ImageMessage{nullptr, m});
  }

  void addColour(int64_t t_ns, ImageMessage msg) {
    const Clock::time_point arrival = Clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (!started_) {
      started_ = true;
      wall0_ = arrival;
      cpu0_ = cpuSeconds();
    }
    sync_->addColour(t_ns, std::move(msg), arrival);
    notifyIfReady();
  }
  void addDepth(int64_t t_ns, ImageMessage msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    sync_->addDepth(t_ns, std::move(msg));
    notifyIfReady();
  }
  void notifyIfReady() {
    if (sync_->readyCount() > 0) ready_cv_.notify_one();
  }

  // ---- decoding (the decoder thread) ----
  void decode() {
    Synchronizer::Frame f;
    while (true) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_cv_.wait(lock, [this] { return sync_->readyCount() > 0 || stopping_; });
        if (!sync_->pop(&f)) {
          if (stopping_) return;
          continue;
        }
        queue_length_ = sync_->readyCount();
      }
      DecodedFrame d;
      d.t_ns = f.t_ns;
      d.arrival = f.arrival;
      d.imu = std::move(f.imu);
      d.image_error = decodeImage(f.colour, &d.image, false);
      if (f.depth) {
        d.had_depth = true;
        d.depth_error = decodeImage(*f.depth, &d.depth, true);
      }
      std::unique_lock<std::mutex> lock(mutex_);
      // The estimator's pace holds the decoder back; frames then wait (and drop) in the
      // synchronizer's bounded queue, undecoded.
      space_cv_.wait(lock, [this] { return decoded_.size() < kDecodedCapacity; });
      decoded_.push_back(std::move(d));
      decoded_cv_.notify_one();
    }
  }

  std::string decodeImage(const ImageMessage& m, cv::Mat* out, bool depth) const {
    if (m.raw) {
      return depth ? rgbdvio::decodeDepthImage(rgbdvio::rawImageView(*m.raw), depth_scale_, out)
                   : rgbdvio::decodeColourImage(rgbdvio::rawImageView(*m.raw), out);
    }
    const sensor_msgs::CompressedImage& c = *m.compressed;
    return depth ? rgbdvio::decodeCompressedDepth(c.format, c.data.data(), c.data.size(), depth_scale_, out)
                 : rgbdvio::decodeCompressedColour(c.format, c.data.data(), c.data.size(), out);
  }

  // ---- estimation (the worker thread) ----
  void work() {
    DecodedFrame frame;
    while (true) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        decoded_cv_.wait(lock, [this] { return !decoded_.empty() || decoder_done_; });
        if (decoded_.empty()) return;  // the decoder has finished and everything is processed
        frame = std::move(decoded_.front());
        decoded_.pop_front();
        space_cv_.notify_one();
      }
      process(frame);
    }
  }

  void process(const DecodedFrame& f) {
    for (const rgbdvio::ImuSample& s : f.imu) estimator_->addImu(s);
    rgbdvio::RgbdFrame frame;
    frame.t_ns = f.t_ns;
    frame.image = f.image;
    std::string err = f.image_error;
    if (err.empty() && (frame.image.cols != camera_width_ || frame.image.rows != camera_height_)) {
      err = "image is " + std::to_string(frame.image.cols) + "x" + std::to_string(frame.image.rows) +
            ", the calibration says " + std::to_string(camera_width_) + "x" + std::to_string(camera_height_);
    }
    if (!err.empty()) {
      ++frames_rejected_;
      ROS_ERROR_STREAM_THROTTLE(
          1.0, "rgbdvio_ros_node: " << image_topic_ << " stamp " << f.t_ns << " ns: " << err << " (frame skipped)");
      return;
    }
    if (f.had_depth) {
      frame.depth = f.depth;
      err = f.depth_error;
      if (err.empty() && frame.depth.size() != frame.image.size()) {
        err = "depth is " + std::to_string(frame.depth.cols) + "x" + std::to_string(frame.depth.rows) +
              ", the colour image " + std::to_string(frame.image.cols) + "x" + std::to_string(frame.image.rows);
      }
      if (!err.empty()) {
        frame.depth.release();
        ++depth_rejected_;
        ROS_ERROR_STREAM_THROTTLE(1.0, "rgbdvio_ros_node: " << depth_topic_ << " near stamp " << f.t_ns
                                                            << " ns: " << err << " (frame used without depth)");
      }
    }
    const rgbdvio::EstimatorResult r = estimator_->addFrame(frame);
    ++frames_processed_;
    estimator_ms_.push_back(r.timing.total_ms);
    if (r.has_pose) publish(r);
    const Clock::time_point done = Clock::now();
    const double latency_ms = 1e3 * std::chrono::duration<double>(done - f.arrival).count();
    latency_ms_.push_back(latency_ms);
    publishDiagnostic(r, latency_ms);
    wall_last_ = done;
    cpu_last_ = cpuSeconds();
    if (!r.message.empty() && r.message.find("reset") != std::string::npos) {
      ROS_WARN_STREAM("rgbdvio_ros_node: t=" << fmt(1e-9 * static_cast<double>(r.t_ns), 3) << " s: " << r.message);
    }
  }

  void publish(const rgbdvio::EstimatorResult& r) {
    const rgbdvio::NavState& s = r.state;
    const ros::Time stamp = rosTime(s.t_ns);
    if (csv_.is_open() && (last_pose_t_ns_ < 0 || s.t_ns > last_pose_t_ns_)) {
      rgbdvio::StampedPose p;
      p.t_ns = s.t_ns;
      p.T_w_b = s.T_w_b();
      p.v_w_b = s.v_w_b;
      csv_ << rgbdvio::vinsCsvRow(p) << std::flush;
      ++poses_written_;
    }
    last_pose_t_ns_ = std::max(last_pose_t_ns_, s.t_ns);

    geometry_msgs::Pose pose;
    pose.position.x = s.p_w_b.x();
    pose.position.y = s.p_w_b.y();
    pose.position.z = s.p_w_b.z();
    pose.orientation.w = s.q_w_b.w();
    pose.orientation.x = s.q_w_b.x();
    pose.orientation.y = s.q_w_b.y();
    pose.orientation.z = s.q_w_b.z();

    nav_msgs::Odometry odom;
    odom.header.stamp = stamp;
    odom.header.frame_id = world_frame_;
    odom.child_frame_id = body_frame_;
    odom.pose.pose = pose;
    // nav_msgs/Odometry: the twist is in the child frame (the body).
    const Eigen::Vector3d v_b = s.q_w_b.conjugate() * s.v_w_b;
    odom.twist.twist.linear.x = v_b.x();
    odom.twist.twist.linear.y = v_b.y();
    odom.twist.twist.linear.z = v_b.z();
    odom_pub_.publish(odom);

    geometry_msgs::TransformStamped tf;
    tf.header = odom.header;
    tf.child_frame_id = body_frame_;
    tf.transform.translation.x = s.p_w_b.x();
    tf.transform.translation.y = s.p_w_b.y();
    tf.transform.translation.z = s.p_w_b.z();
    tf.transform.rotation = pose.orientation;
    tf_->sendTransform(tf);

    geometry_msgs::PoseStamped ps;
    ps.header = odom.header;
    ps.pose = pose;
    path_.poses.push_back(ps);
    if (path_.poses.size() > path_max_poses_) path_.poses.erase(path_.poses.begin());
    path_.header.stamp = stamp;
    if (path_pub_.getNumSubscribers() > 0) path_pub_.publish(path_);

    if (cloud_pub_.getNumSubscribers() > 0) {
      const std::vector<rgbdvio::LandmarkEstimate> points = estimator_->windowLandmarks();
      sensor_msgs::PointCloud2 cloud;
      cloud.header = odom.header;
      sensor_msgs::PointCloud2Modifier modifier(cloud);
      modifier.setPointCloud2FieldsByString(1, "xyz");
      modifier.resize(points.size());
      sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
      for (const rgbdvio::LandmarkEstimate& lm : points) {
        *x = static_cast<float>(lm.p_w.x());
        *y = static_cast<float>(lm.p_w.y());
        *z = static_cast<float>(lm.p_w.z());
        ++x;
        ++y;
        ++z;
      }
      cloud_pub_.publish(cloud);
    }
  }

  void publishDiagnostic(const rgbdvio::EstimatorResult& r, double latency_ms) {
    diagnostic_msgs::DiagnosticArray array;
    array.header.stamp = rosTime(r.t_ns);
    diagnostic_msgs::DiagnosticStatus st;
    st.name = "rgbdvio_ros_node: estimator";
    st.hardware_id = image_topic_;
    switch (r.status) {
      case rgbdvio::EstimatorStatus::ok:
        st.level = diagnostic_msgs::DiagnosticStatus::OK;
        break;
      case rgbdvio::EstimatorStatus::lost:
        st.level = diagnostic_msgs::DiagnosticStatus::ERROR;
        break;
      default:  // initializing, degraded_vio, imu_only
        st.level = diagnostic_msgs::DiagnosticStatus::WARN;
    }
    st.message = rgbdvio::toString(r.status);
    int64_t dropped = 0, queued = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      dropped = sync_->counts().frames_dropped;
      queued = static_cast<int64_t>(queue_length_);
    }
    const auto kv = [&st](const std::string& key, const std::string& value) {
      diagnostic_msgs::KeyValue k;
      k.key = key;
      k.value = value;
      st.values.push_back(k);
    };
    kv("status", rgbdvio::toString(r.status));
    kv("keyframe", r.is_keyframe ? "1" : "0");
    kv("features", std::to_string(r.num_features));
    kv("features_with_depth", std::to_string(r.num_features_with_depth));
    kv("landmarks", std::to_string(r.num_landmarks));
    kv("estimator_ms", fmt(r.timing.total_ms, 3));
    kv("latency_ms", fmt(latency_ms, 3));
    kv("queue_length", std::to_string(queued));
    kv("frames_dropped", std::to_string(dropped));
    kv("td_ms", fmt(1e3 * r.td_s, 3));
    kv("message", r.message);
    array.status.push_back(st);
    diag_pub_.publish(array);
  }

  static double percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t k = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  }
  static double mean(const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  }

  void printSummary() {
    const rgbdvio_ros::FrameSynchronizerCounts c = sync_->counts();
    const double wall_s = started_ ? std::chrono::duration<double>(wall_last_ - wall0_).count() : 0.0;
    const double cpu_percent = wall_s > 0.0 ? 100.0 * (cpu_last_ - cpu0_) / wall_s : 0.0;
    const rgbdvio::EstimatorStats& st = estimator_->stats();
    std::ostringstream os;
    os << "rgbdvio_ros_node: frames received " << c.colour_received << ", processed " << frames_processed_
       << ", dropped (queue full) " << c.frames_dropped << ", out of order " << c.frames_out_of_order << ", rejected "
       << frames_rejected_ << ", without depth " << c.frames_without_depth << ", released before their IMU "
       << c.frames_before_imu << "; IMU samples " << c.imu_received << ", dropped " << c.imu_dropped << "\n";
    os << "rgbdvio_ros_node: latency per frame [ms] (colour message in to odometry out): mean "
       << fmt(mean(latency_ms_)) << ", p50 " << fmt(percentile(latency_ms_, 0.5)) << ", p99 "
       << fmt(percentile(latency_ms_, 0.99)) << ", max " << fmt(percentile(latency_ms_, 1.0)) << "; estimator mean "
       << fmt(mean(estimator_ms_)) << ", p99 " << fmt(percentile(estimator_ms_, 0.99)) << "\n";
    os << "rgbdvio_ros_node: CPU " << fmt(cpu_percent, 1) << " % of one core over " << fmt(wall_s, 2)
       << " s (first colour message to last frame processed); poses written " << poses_written_ << " to "
       << (csv_path_.empty() ? "no CSV" : csv_path_) << "; keyframes " << st.keyframes << ", resets " << st.resets
       << ", window solves " << st.window_solves << " (" << st.window_solves_unconverged << " stopped early)\n";
    std::cout << os.str() << std::flush;
    if (!stats_file_.empty()) {
      std::ofstream js(stats_file_);
      js << "{\n  \"frames_received\": " << c.colour_received << ",\n  \"frames_processed\": " << frames_processed_
         << ",\n  \"frames_dropped\": " << c.frames_dropped << ",\n  \"frames_out_of_order\": " << c.frames_out_of_order
         << ",\n  \"frames_rejected\": " << frames_rejected_ << ",\n  \"depth_rejected\": " << depth_rejected_
         << ",\n  \"frames_without_depth\": " << c.frames_without_depth
         << ",\n  \"frames_before_imu\": " << c.frames_before_imu << ",\n  \"imu_received\": " << c.imu_received
         << ",\n  \"imu_dropped\": " << c.imu_dropped << ",\n  \"depth_unused\": " << c.depth_unused
         << ",\n  \"latency_mean_ms\": " << mean(latency_ms_)
         << ",\n  \"latency_p50_ms\": " << percentile(latency_ms_, 0.5)
         << ",\n  \"latency_p99_ms\": " << percentile(latency_ms_, 0.99)
         << ",\n  \"latency_max_ms\": " << percentile(latency_ms_, 1.0)
         << ",\n  \"estimator_mean_ms\": " << mean(estimator_ms_)
         << ",\n  \"estimator_p99_ms\": " << percentile(estimator_ms_, 0.99) << ",\n  \"cpu_percent\": " << cpu_percent
         << ",\n  \"wall_s\": " << wall_s << ",\n  \"poses_written\": " << poses_written_
         << ",\n  \"window_solves\": " << st.window_solves
         << ",\n  \"window_solves_unconverged\": " << st.window_solves_unconverged << "\n}\n";
      if (!js) std::cerr << "rgbdvio_ros_node: " << stats_file_ << ": write failed\n";
    }
  }

  // configuration
  std::string image_topic_, depth_topic_, imu_topic_, world_frame_, body_frame_, csv_path_, stats_file_;
  int camera_width_ = 0, camera_height_ = 0;
  double depth_scale_ = 1000.0;
  double accel_scale_ = 1.0;
  size_t path_max_poses_ = 10000;

  // shared between the threads (mutex_)
  std::mutex mutex_;
  std::condition_variable ready_cv_;    ///< the synchronizer has a frame ready
  std::condition_variable decoded_cv_;  ///< a decoded frame waits for the estimator
  std::condition_variable space_cv_;    ///< the decoded hand-over has room
  std::deque<DecodedFrame> decoded_;
  bool decoder_done_ = false;
  std::unique_ptr<Synchronizer> sync_;
  bool stopping_ = false;
  bool started_ = false;
  size_t queue_length_ = 0;
  Clock::time_point wall0_;
  double cpu0_ = 0.0;

  // the worker's
  std::unique_ptr<rgbdvio::Estimator> estimator_;
  std::ofstream csv_;
  nav_msgs::Path path_;
  int64_t last_pose_t_ns_ = -1;
  int64_t frames_processed_ = 0, frames_rejected_ = 0, depth_rejected_ = 0, poses_written_ = 0;
  std::vector<double> latency_ms_, estimator_ms_;
  Clock::time_point wall_last_;
  double cpu_last_ = 0.0;

  ros::Publisher odom_pub_, path_pub_, cloud_pub_, diag_pub_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  ros::Subscriber imu_sub_, colour_sub_, depth_sub_;
  std::thread decoder_, worker_;
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // log lines reach a file (roslaunch, tests) as they come
  // As rgbdvio_run: single-threaded OpenCV, and no trimming of the detector's temporaries.
  cv::setNumThreads(1);
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  ros::init(argc, argv, "rgbdvio_ros_node");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  try {
    RgbdvioNode node(nh, pnh);
    ros::spin();  // until SIGINT or rosnode kill
    node.stop();
  } catch (const rgbdvio::Error& e) {
    std::cerr << "rgbdvio_ros_node: " << e.what() << "\n";
    return kExitBadInput;
  }
  return 0;
}
