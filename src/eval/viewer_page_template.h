// The viewer page's fixed text: the HTML head and style, the panels, and the page's own script,
// which reads the scene JSON (viewer_scene_json.h), draws it with three.js and binds the slider,
// the play button and the layer checkboxes. Internal to the library.
#pragma once

namespace rgbdvio::viewer_detail {

/// The page up to the title's text (which the caller escapes and appends).
extern const char* const kPageHead;
/// From the end of the title to the start of the first script: the style and the panels.
extern const char* const kPageStyle;
/// The page's own script (inside a script element, after three.js and the scene JSON).
extern const char* const kPageScript;

}  // namespace rgbdvio::viewer_detail
