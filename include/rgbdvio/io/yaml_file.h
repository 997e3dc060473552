// Opening an OpenCV YAML file safely: OpenCV 4.6's parser loops forever on some malformed
// indentation (found by fuzzing, docs/fuzzing.md), so the layout is checked first, and every
// parser exception becomes a ConfigError naming the file.
#pragma once

#include <opencv2/core/persistence.hpp>

#include <string>

namespace rgbdvio {

/// Throws ConfigError "path:line: ..." when a block line's indentation matches no enclosing
/// level, a tab indents a line, or flow brackets do not balance. Lines inside a flow sequence
/// or map ([ ... ] over several lines) are not indentation-checked.
void checkYamlLayout(const std::string& path);

/// checkYamlLayout(), then cv::FileStorage in READ | FORMAT_YAML mode. Throws ConfigError for a
/// missing or unreadable file and for any parser error.
cv::FileStorage openYamlFile(const std::string& path);

}  // namespace rgbdvio
