// The HTML viewer's page as text: three.js inlined (and named when missing), the scene's data
// aligned, escaped and thinned. What the page draws is checked in a browser by
// tests/viewer_test.py (ctest viewer_*).
#include <rgbdvio/error.h>
#include <rgbdvio/eval/html_viewer.h>

#include <gtest/gtest.h>

#include "test_helpers.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace rgbdvio {
namespace {
using test::kPi;
using test::stampedPose;


/// A folder with the layout of Debian's libjs-three whose scripts are one marker line each.
std::string fakeThreeJs(const std::string& name) {
  const std::filesystem::path root =
      std::filesystem::path(RGBDVIO_TEST_TMP_DIR) / (name + "_" + std::to_string(::getpid()));
  const char* const files[] = {"build/three.min.js",
                               "examples/js/controls/OrbitControls.js",
                               "examples/js/lines/LineSegmentsGeometry.js",
                               "examples/js/lines/LineGeometry.js",
                               "examples/js/lines/LineMaterial.js",
                               "examples/js/lines/LineSegments2.js",
                               "examples/js/lines/Line2.js"};
  int k = 0;
  for (const char* f : files) {
    const std::filesystem::path path = root / f;
    std::filesystem::create_directories(path.parent_path());
    std::ofstream(path) << "var marker" << k++ << " = '</SCRIPT> in a string';\n";
  }
  return root.string();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}


TEST(HtmlViewer, NamesTheMissingThreeJsAndItsPackage) {
  try {
    viewerHtml(ViewerScene{}, "/nonexistent/three");
    FAIL() << "no exception";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/nonexistent/three/build/three.min.js"), std::string::npos) << what;
    EXPECT_NE(what.find("libjs-three"), std::string::npos) << what;
  }
}

TEST(HtmlViewer, InlinesEveryScriptAndKeepsTheirScriptEndsInside) {
  const std::string page = viewerHtml(ViewerScene{}, fakeThreeJs("viewer_inline"));
  for (int k = 0; k < 7; ++k) EXPECT_EQ(count(page, "var marker" + std::to_string(k) + " = "), 1u) << k;
  EXPECT_EQ(count(page, "<\\/SCRIPT> in a string"), 7u);
  // Seven scripts, the scene's data and the page's own script: nine elements, nine ends.
  EXPECT_EQ(count(page, "<script"), 9u);
  EXPECT_EQ(count(page, "</script>"), 9u);
  EXPECT_EQ(page.find(" src="), std::string::npos);
}

TEST(HtmlViewer, SceneIsAlignedAndEscaped) {
  ViewerScene scene;
  scene.title = "a </script> \"title\" & <b>";
  for (int i = 0; i < 4; ++i) scene.ground_truth.push_back(stampedPose(1'000'000'000 + i * 100'000'000, {1.0 * i, 0, 0}));
  ViewerEstimate e;
  e.label = "est";
  e.scored = true;
  for (int i = 0; i < 4; ++i) e.trajectory.push_back(stampedPose(1'050'000'000 + i * 100'000'000, {1.0 * i, 0, 0}));
  // x_gt = R_z(90°) x_est + (1, 2, 3); the estimate's poses 0, 1, 3 are matched.
  e.evaluation.ate.alignment.R_gt_est = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  e.evaluation.ate.alignment.p_gt_est = Eigen::Vector3d(1, 2, 3);
  e.evaluation.matches = {{0, 0, 0}, {1, 1, 0}, {3, 3, 0}};
  e.evaluation.ate.errors_m = {0.25, 0.5, 0.125};
  scene.estimates.push_back(e);
  scene.map_points.push_back(Eigen::Vector3d(0, 1, 0));  // in the estimate's frame: (0, 2, 3) aligned
  scene.frames.push_back({1'050'000'000, "initializing", 12, 7, true});
  scene.frames.push_back({1'150'000'000, "ok", 15, 9, false});

  const std::string page = viewerHtml(scene, fakeThreeJs("viewer_scene"));
  EXPECT_NE(page.find("<title>a &lt;/script&gt; \"title\" &amp; &lt;b&gt;</title>"), std::string::npos);
  EXPECT_NE(page.find("{\"title\":\"a <\\/script> \\\"title\\\" & <b>\""), std::string::npos);
  // Times from the earliest stamp (the ground truth's); the ground truth as it is.
  EXPECT_NE(page.find("\"gt\":{\"label\":\"ground truth\",\"path\":{\"t\":[0,0.1000,0.2000,0.3000],"
                      "\"p\":[0,0,0,1.0000,0,0,2.0000,0,0,3.0000,0,0]"),
            std::string::npos);
  // The estimate through the alignment: (i, 0, 0) → (1, 2 + i, 3); unmatched pose 2 has no error.
  EXPECT_NE(page.find("\"path\":{\"t\":[0.0500,0.1500,0.2500,0.3500],\"p\":[1.0000,2.0000,3.0000,1.0000,3.0000,"
                      "3.0000,1.0000,4.0000,3.0000,1.0000,5.0000,3.0000],\"q\":[0,0,0.70711,0.70711,"),
            std::string::npos);
  EXPECT_NE(page.find("\"err\":[0.2500,0.5000,null,0.1250]"), std::string::npos);
  EXPECT_NE(page.find("\"map\":[0,2.000,3.000]"), std::string::npos);
  EXPECT_NE(page.find("\"frames\":{\"t\":[0.0500,0.1500],\"status_names\":[\"initializing\",\"ok\"],"
                      "\"status\":[0,1],\"tracks\":[12,15],\"tracks_with_depth\":[7,9],\"keyframe\":[1,0]}"),
            std::string::npos);
}

TEST(HtmlViewer, ThinsLongTrajectoriesKeepingTheLastPose) {
  ViewerScene scene;
  const int n = 50'001;
  for (int i = 0; i < n; ++i) scene.ground_truth.push_back(stampedPose(int64_t{i} * 5'000'000, {0.001 * i, 0, 0}));
  const std::string page = viewerHtml(scene, fakeThreeJs("viewer_thin"));
  const std::size_t t0 = page.find("\"path\":{\"t\":[");
  ASSERT_NE(t0, std::string::npos);
  const std::size_t t1 = page.find(']', t0);
  const std::string times = page.substr(t0, t1 - t0);
  const std::size_t drawn = count(times, ",") + 1;
  EXPECT_LE(drawn, 20001u);
  EXPECT_GE(drawn, 16667u);  // every third pose of 50 001, and the last
  EXPECT_NE(times.find(",250.0000"), std::string::npos) << "the last pose (t = 250 s) is drawn";
}

}  // namespace
}  // namespace rgbdvio
