// Which cv::dnn backend and target a detector runs on, without pulling opencv2/dnn.hpp into the
// headers of every user; the COCO class names shared by the COCO-trained models.
#pragma once

#include <string>
#include <vector>

namespace wroma {

/// cv::dnn::DNN_BACKEND_OPENCV (the built-in CPU/OpenCL implementation) or DNN_BACKEND_DEFAULT.
enum class DnnBackend { kOpenCv, kDefault };
/// cv::dnn::DNN_TARGET_CPU, DNN_TARGET_OPENCL or DNN_TARGET_OPENCL_FP16.
enum class DnnTarget { kCpu, kOpenCl, kOpenClFp16 };

/// The 80 COCO detection classes in their 0-based contiguous order ("person" = 0, "cup" = 41,
/// "bowl" = 45), as NanoDet, YOLO and most COCO detectors number them.
const std::vector<std::string>& cocoClassNames();

/// Folder of the installed models: $WROMA_MODEL_DIR when set, else the build's default
/// (/usr/local/share/rgbdvio/models, where models/fetch_nanodet.sh installs NanoDet).
std::string defaultModelDir();

}  // namespace wroma
