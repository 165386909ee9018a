// The ImGui control panel: lens and sampling controls, view selector, legend, pixel inspector,
// status and file actions. It only edits ViewerControls and reports button presses; the app
// decides what a change means (a restart, a new exposure, ...).
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "app/viewer/render_session.h"

namespace fdof::view {

constexpr float kPanelWidth = 340.0f;  // window pixels; the image area is the rest of the window

// What the user controls. A change of a lens or sampling field restarts the render; the
// display fields only change how the current one is shown.
struct ViewerControls {
  float focus_m = 1.0f;
  float fstop = 2.8f;
  bool pinhole = false;
  int blades = 0;  // 0 = disk
  float blade_rotation_deg = 0.0f;
  int bounces = 1;
  Method method = Method::fourier;
  float target_error = 0.05f;  // fourier: the last pass's E
  float max_image_spp = 4.0f;  // fourier: N_s, image samples per pixel at most
  int max_lens_spp = 256;      // fourier: N_l, lens samples per image sample at most
  bool refinement = true;      // fourier: density floors where the samples disagree with the analysis
  int max_spp = 1024;          // stratified
  int seed = 0;
  int view = 0;  // index into kViews
  float exposure_ev = 0.0f;  // within +-kMaxExposureEv, the slider's range and the keys'
  bool tonemap = false;
  bool sample_overlay = false;  // fourier: the image samples as points, coloured by lens count
  std::vector<std::string> recent;  // scenes opened, most recent first (at most kMaxRecent)
};

// Ctrl+click types a value past a slider's range: the lens is kept to what renders. A typed f/0
// was an infinite aperture (a black frame, and an EXR saying so); a focus of 0 or less, a plane
// at or behind the lens. A focus that is not positive becomes `fallback_focus_m`.
constexpr float kMinTypedFocus = 1e-4f, kMaxTypedFocus = 1e9f;   // metres
constexpr float kMinTypedFstop = 0.05f, kMaxTypedFstop = 1e4f;
void keep_lens_valid(ViewerControls& controls, float fallback_focus_m);

constexpr float kMaxExposureEv = 10.0f;

constexpr size_t kMaxRecent = 8;
// Puts `path` first in the recent list (once), keeping at most kMaxRecent.
void remember_recent(ViewerControls& controls, const std::string& path);

// Editable text fields (ImGui edits fixed buffers in place).
struct PanelText {
  char scene_path[1024] = "";
  char reference_path[1024] = "";
  char export_path[1024] = "";
  char png_path[1024] = "";
};

// The image values under the cursor.
struct HoverInfo {
  int x = 0, y = 0;     // image pixel
  float rgba[4] = {};   // linear beauty
  float depth = 0.0f;   // metres; >= kMissDepth = no surface
  // Method fourier: every map's value at the pixel, by view name (coc, bandwidth, ...).
  std::vector<std::pair<std::string, float>> maps;
};

// Read-only facts the panel shows.
struct PanelStatus {
  std::string scene;
  int width = 0, height = 0;         // render size, pixels
  float focal_length_m = 0.0f;
  float focus_min_m = 0.05f, focus_max_m = 100.0f;  // focus slider range
  bool loading = true;
  const Snapshot* shown = nullptr;   // the image on screen (may be an older generation)
  uint64_t generation = 0;           // the generation being rendered
  std::optional<HoverInfo> hover;  // the last pixel under the cursor
  bool hover_live = false;         // the cursor is on it now (else its values show dimmed)
  float zoom = 1.0f;
  unsigned colormap_texture = 0;
  std::string message;               // the last action's outcome
  bool message_is_error = false;
  std::string worker_error;
  std::vector<std::string> warnings;
  int max_spp = 0;                   // the budget now (may be below the shown spp)
  float range_min = 0.0f, range_max = 0.0f;  // the scalar view's colour range (0, 0 = no data)
  std::string range_note;            // what its colours cannot say ("every pixel 0", "data 1 to 256, clipped")
  std::string no_data_reason;        // why the scalar view has no data, where it has none
  float overlay_max_lens = 0.0f;     // the sample overlay's colour range: 1 to this many lens samples (0 = none)
  // Error against time for the live plot: relMSE against a loaded reference, else (fourier)
  // the target error of each pass; empty = nothing to plot.
  const std::vector<float>* error_history = nullptr;
  bool error_is_relmse = false;
  std::string reference;             // the loaded reference's path ("" = none)
  double reference_relmse = -1.0;    // the image on screen against it (< 0 = none)
  std::string reference_mismatch;    // how the reference's lens differs from the image's ("" = none)
};

struct PanelActions {
  bool export_exr = false;
  bool save_png = false;
  bool fit = false;
  bool one_to_one = false;
  std::string open_scene;  // a scene to open ("" = none)
  bool load_reference = false;
};

// Keyboard shortcuts, listed in the panel's help section.
enum class ShortcutAction { fit, one_to_one, next_view, previous_view, overlay, export_exr, save_png, exposure_up, exposure_down, panel };
struct Shortcut {
  int key;              // GLFW key code (ImGui 1.86 indexes its key state by the backend's codes)
  const char* label;    // as shown in the help
  ShortcutAction action;
  const char* what;
  bool ctrl = false;    // with Ctrl held: the ones that write files, so that text typed while no
                        // field has the keyboard writes nothing
};
const std::vector<Shortcut>& shortcuts();

PanelActions draw_panel(ViewerControls& controls, PanelText& text, const PanelStatus& status, int window_height);
// With the panel hidden: a line in the window's corner saying how to bring it back, and the
// footer's message.
void draw_hidden_panel_hint(const PanelStatus& status);

}  // namespace fdof::view
