// The viewer's scene as JSON: the trajectories (the estimates moved into the ground truth's frame
// by their alignment, with the error of each pose), the map points, the frames' status and tracks,
// and the ATE/RPE summary, with times in seconds from the scene's first stamp. The text is safe
// inside a script element. Internal to the library.
#pragma once

#include <rgbdvio/eval/html_viewer.h>

#include <string>

namespace rgbdvio::viewer_detail {

/// The JSON object the page's script reads (viewer_page_template.h).
std::string sceneJson(const ViewerScene& scene);

}  // namespace rgbdvio::viewer_detail
