// The viewer's state and per-frame logic: loads the scene off the UI thread, owns the render
// session, turns control changes into restarts, uploads fresh snapshots, handles mouse input on
// the image and runs the script. main.cpp owns the window and the frame loop around it.
#pragma once
#include <atomic>
#include <chrono>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>
#include <thread>

#include "app/viewer/gl_image.h"
#include "app/viewer/reference.h"
#include "app/viewer/render_session.h"
#include "app/viewer/script.h"
#include "app/viewer/ui.h"
#include "core/setup.h"

namespace fdof::view {

struct ViewerOptions {
  std::string scene;
  int width = 0, height = 0;  // render size, pixels; 0 = as `fdof render` picks (640 wide)
  std::string script;
  std::string frame_log;
};

// Everything built from the scene file, on the loader thread.
struct LoadedScene {
  std::unique_ptr<Scene> scene;  // a pointer: the context points into it
  std::unique_ptr<SceneContext> context;
  ResolvedCamera camera;
  float near_depth_m = 0.05f;  // the focus slider's range: half the nearest surface's depth to 1.25 times the farthest
  float far_depth_m = 100.0f;
};

class ViewerApp final : public ScriptHost {
 public:
  // Needs the GL context current (compiles the shaders); starts loading the scene.
  ViewerApp(ViewerOptions options, std::optional<ScriptRunner> script, const std::string& shader_dir);
  ~ViewerApp() override;

  // A key pressed (a GLFW key code), from the window's key callback, for the next update's
  // shortcuts: ImGui 1.86 reads keys as their state at the frame, and lost a press and release
  // that fell within one frame (a quick tap).
  // A key pressed (GLFW key code) with the Ctrl key held or not.
  void key_pressed(int key, bool ctrl = false) { pressed_keys_.push_back({key, ctrl}); }
  // The frame's work between ImGui::NewFrame() and drawing: window size in window pixels.
  void update(double now_seconds, int window_width, int window_height);
  // Compiles the image shader's variants before the first frame (see GlImage::warm_up), and
  // readies the beauty layer's storage at the image size asked for (GlImage::reserve).
  void warm_up(int window_width, int window_height);
  // Draws the image; call before rendering ImGui's draw data.
  void draw(int window_width, int window_height);
  // After the frame is drawn, before the swap: takes a pending screenshot.
  void after_draw(int framebuffer_width, int framebuffer_height);
  // Set once the viewer should close: 0 after `quit`, 2 after a script or scene error.
  std::optional<int> exit_code() const { return exit_code_; }
  // True while something will change without user input (loading, a script, a fresh
  // snapshot, a file being written): the loop keeps drawing frames.
  bool wants_frame() const;
  // Waits for the files still being written (their errors count as script errors) and
  // returns the exit code.
  int finish();
  // The scene on screen (the window's title follows it).
  const std::string& scene_path() const { return options_.scene; }

  // Loads another scene in the background; the current one stays on screen until it is ready
  // (and stays if it fails). "" = started.
  std::string open_scene(const std::string& path) override;
  std::string load_reference(const std::string& path) override;

  std::string set_parameter(const std::string& key, double value) override;
  std::string set_view(const std::string& name) override;
  std::string set_method(const std::string& name) override;
  std::string click(int x, int y) override;
  bool passes_reached(int passes) override;
  std::string screenshot(const std::string& path, int line) override;
  std::string export_exr(const std::string& path, int line) override;
  void quit() override { exit_code_ = 0; }

 private:
  struct RenderKey {
    float focus = 0, aperture = 0, rotation = 0;
    int blades = 0, bounces = 0, seed = 0;
    Method method = Method::stratified;
    float target_error = 0;
    float max_image_spp = 0;
    int max_lens_spp = 0;
    bool refinement = false;
    bool operator==(const RenderKey&) const = default;
  };
  void poll_loading(int window_width, int window_height);
  void poll_snapshot();
  void handle_mouse(int window_width, int window_height);
  void handle_keys(PanelActions& actions);
  void apply_controls();
  RenderKey render_key() const;
  RenderRequest make_request() const;
  std::string focus_at(int x, int y);
  std::string save_png(const std::string& path);
  DrawSettings draw_settings() const;
  const MapLayer* shown_map() const;  // the current view's map on screen (not depth), or none
  // Why the current scalar view has no data (the legend's words).
  std::string no_data_reason() const;
  PanelStatus panel_status() const;
  // Writes a file on a background thread so PNG and EXR encoding never stalls a frame.
  // script_line > 0: a failure ends the script run.
  void start_write(const std::string& path, int script_line, std::function<void()> write);
  void poll_writes(bool wait);
  void upload_current_layer();
  void report(const std::string& message, bool error);
  void fail(const std::string& message, int code);

  ViewerOptions options_;
  std::string scene_name_;
  GlImage image_;
  std::thread loader_;
  std::atomic<bool> load_done_{false};
  void start_loading(const std::string& path);
  std::string loading_path_;
  std::unique_ptr<LoadedScene> incoming_;  // written by the loader before load_done_
  std::unique_ptr<LoadedScene> loaded_;    // the scene on screen
  std::string load_error_;
  LoadedScene* scene_ = nullptr;         // set on the UI thread once loaded
  std::unique_ptr<RenderSession> session_;
  ViewerControls controls_;
  PanelText text_;
  std::optional<RenderKey> started_;  // what the current generation renders
  int started_max_spp_ = 0;
  // Shared with background writers, which export it without copying.
  std::shared_ptr<const Snapshot> shown_;
  uint64_t shown_serial_ = 0;                     // counts snapshots taken
  std::map<std::string, uint64_t> uploaded_;      // layer -> serial of the snapshot on the GPU
  uint64_t overlay_serial_ = 0;                   // serial of the samples on the GPU
  std::optional<Image> reference_;                // RGB, the render's size
  std::string reference_path_;
  ReferenceSettings reference_settings_;           // the lens its header says it was made with
  ReferenceErrors reference_errors_;              // of the image on screen
  ErrorHistory history_;
  struct Write {
    std::string path;
    int script_line = 0;
    std::future<std::string> error;  // "" = written
  };
  std::vector<Write> writes_;
  std::optional<HoverInfo> hover_;  // the last pixel under the cursor
  bool hover_live_ = false;        // the cursor is on it now
  size_t warnings_before_load_ = 0;  // the warnings collected before the scene being opened
  ImageViewport viewport_;
  // Whether the image still fits the window as Fit (or the scene's load) left it: a resize then
  // fits it again; after a zoom or pan, a resize keeps the image's centre where it was.
  bool viewport_fitted_ = true;
  bool panel_hidden_ = false;  // H: the image has the whole window
  float panel_width() const { return panel_hidden_ ? 0.0f : kPanelWidth; }
  glm::vec2 last_area_size_{0.0f};
  std::optional<ScriptRunner> script_;
  std::string pending_screenshot_;
  int pending_screenshot_line_ = 0;
  std::optional<int> exit_code_;
  // The last action's outcome, shown for a while (an error longer): a message that outlived its
  // action (a focus since changed another way, an old error) misled.
  std::vector<std::pair<int, bool>> pressed_keys_;  // (key, ctrl) since the last update
  std::string message_;
  bool message_is_error_ = false;
  std::chrono::steady_clock::time_point message_time_;
};

}  // namespace fdof::view
