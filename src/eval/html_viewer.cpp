// The viewer page: the fixed HTML, style and script (viewer_page_template.h), Debian's three.js
// read from disk and inlined, and the scene as JSON (viewer_scene_json.h), all in one HTML string.
#include <rgbdvio/eval/html_viewer.h>

#include "viewer_page_template.h"
#include "viewer_scene_json.h"

#include <rgbdvio/error.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifndef RGBDVIO_THREE_JS_DIR
#define RGBDVIO_THREE_JS_DIR "/usr/share/javascript/three"
#endif

namespace rgbdvio {
namespace {

/// The scripts inlined, in load order: three.js, then the examples that attach to its global.
const char* const kThreeScripts[] = {
    "build/three.min.js",
    "examples/js/controls/OrbitControls.js",
    "examples/js/lines/LineSegmentsGeometry.js",
    "examples/js/lines/LineGeometry.js",
    "examples/js/lines/LineMaterial.js",
    "examples/js/lines/LineSegments2.js",
    "examples/js/lines/Line2.js",
};

std::string readScript(const std::string& dir, const std::string& name) {
  const std::string path = dir + "/" + name;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw DataError(path +
                    ": cannot read three.js for the HTML viewer (install Debian's libjs-three, or configure "
                    "RGBDVIO_THREE_JS_DIR to a folder with its layout)");
  }
  std::ostringstream os;
  os << in.rdbuf();
  std::string text = os.str();
  // A script element ends at the first "</script" whatever the JavaScript around it means;
  // three.js has none, but a later release might, in a string.
  for (std::size_t at = 0; at + 8 <= text.size(); ++at) {
    if (text[at] != '<' || text[at + 1] != '/') continue;
    std::string word = text.substr(at + 2, 6);
    std::transform(word.begin(), word.end(), word.begin(), [](unsigned char c) { return std::tolower(c); });
    if (word == "script") text.insert(at + 1, "\\");
  }
  return text;
}

/// Escapes text for an HTML element's content.
std::string htmlText(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') {
      out += "&lt;";
    } else if (c == '>') {
      out += "&gt;";
    } else if (c == '&') {
      out += "&amp;";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

std::string defaultThreeJsDir() {
  return RGBDVIO_THREE_JS_DIR;
}

std::string viewerHtml(const ViewerScene& scene, const std::string& three_js_dir) {
  std::string page = viewer_detail::kPageHead;
  page += htmlText(scene.title.empty() ? std::string("rgbdvio viewer") : scene.title);
  page += viewer_detail::kPageStyle;
  for (const char* name : kThreeScripts) {
    page += "<script>/* ";
    page += name;
    page += " of three.js (MIT licence), inlined */\n";
    page += readScript(three_js_dir, name);
    page += "\n</script>\n";
  }
  page += "<script type=\"application/json\" id=\"rgbdvio-scene\">";
  page += viewer_detail::sceneJson(scene);
  page += "</script>\n<script>";
  page += viewer_detail::kPageScript;
  page += "</script>\n</body>\n</html>\n";
  return page;
}

std::vector<ViewerEstimate> viewerEstimates(const std::vector<ComparedEstimate>& compared) {
  std::vector<ViewerEstimate> out;
  for (const ComparedEstimate& c : compared) {
    ViewerEstimate e;
    e.label = c.label;
    e.scored = c.scored;
    e.error = c.error;
    if (c.scored) {
      e.trajectory = readTrajectory(c.path);
      e.evaluation = c.result;
    }
    out.push_back(std::move(e));
  }
  return out;
}

void writeViewerHtml(const std::string& html_path, const ViewerScene& scene, const std::string& three_js_dir) {
  const std::string page = viewerHtml(scene, three_js_dir);
  std::ofstream out(html_path, std::ios::binary);
  out << page;
  if (!out.good()) throw DataError(html_path + ": cannot write the HTML viewer");
}

}  // namespace rgbdvio
