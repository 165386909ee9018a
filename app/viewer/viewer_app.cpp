#include "app/viewer/viewer_app.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "app/viewer/gl_functions.h"
#include "app/viewer/settings.h"
#include "core/error.h"
#include "core/exr_io.h"
#include "core/render_output.h"

namespace fdof::view {
namespace {

// Warnings arrive from the loader thread; the panel lists them and stderr gets them too.
std::mutex g_warnings_mutex;
std::vector<std::string> g_warnings;
void collect_warning(const std::string& message) {
  std::fprintf(stderr, "fdof-view: warning: %s\n", message.c_str());
  std::lock_guard<std::mutex> lock(g_warnings_mutex);
  g_warnings.push_back(message);
}

void make_parent_folder(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ignored;  // a failure shows up as the write's own error
  if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
}

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

}  // namespace

ViewerApp::ViewerApp(ViewerOptions options, std::optional<ScriptRunner> script, const std::string& shader_dir)
    : options_(std::move(options)), image_(shader_dir), script_(std::move(script)) {
  set_warning_sink(collect_warning);
  if (options_.script.empty()) load_settings(controls_);
  start_loading(options_.scene);
}

std::string ViewerApp::open_scene(const std::string& path) {
  if (loader_.joinable() && !load_done_.load()) return "still loading " + loading_path_;
  if (loader_.joinable()) loader_.join();
  start_loading(path);
  report("loading " + path + " ...", false);
  return "";
}

void ViewerApp::start_loading(const std::string& path) {
  loading_path_ = path;
  load_error_.clear();
  {
    std::lock_guard<std::mutex> lock(g_warnings_mutex);
    warnings_before_load_ = g_warnings.size();
  }
  load_done_ = false;
  loader_ = std::thread([this, path] {
    // Before any TBB work, so Embree's and the renderer's worker threads inherit it.
    lower_thread_priority();
    try {
      auto l = std::make_unique<LoadedScene>();
      l->scene = std::make_unique<Scene>(load_scene(path));
      l->context = make_scene_context(*l->scene);
      CameraSettings settings;
      settings.width = options_.width;
      settings.height = options_.height;
      l->camera = resolve_camera(*l->scene, *l->context, settings);
      const auto [lo, hi] = depth_range(render_depth_map(*l->context, l->camera.camera));
      const float focus = l->camera.lens.focus_distance;
      // From half the nearest surface's depth (a focus in front of it blurs everything) and
      // never past the camera's own focus; a scene with no surface in view keeps 5 cm to 100 m.
      l->near_depth_m = hi > 0.0f ? std::min(0.5f * lo, 0.8f * focus) : std::min(0.05f, 0.8f * focus);
      l->far_depth_m = std::max(hi > 0.0f ? 1.25f * hi : 100.0f, 1.25f * focus);
      incoming_ = std::move(l);
    } catch (const std::exception& e) {
      load_error_ = e.what();
    }
    load_done_ = true;
  });
}

ViewerApp::~ViewerApp() {
  if (options_.script.empty())
    if (const std::string error = save_settings(controls_); !error.empty()) std::fprintf(stderr, "fdof-view: %s\n", error.c_str());
  session_.reset();  // joins the worker before the scene it renders goes
  if (loader_.joinable()) loader_.join();
  set_warning_sink(nullptr);
}

void ViewerApp::update(double now_seconds, int window_width, int window_height) {
  poll_loading(window_width, window_height);
  poll_writes(false);
  if (exit_code_) return;
  poll_snapshot();
  if (script_ && scene_) {
    const std::string error = script_->step(*this, now_seconds);
    if (!error.empty()) fail(error, 2);
    const std::string worker = session_->error();
    if (!worker.empty()) fail("fdof-view: render failed: " + worker, 1);
    if (exit_code_) return;
  }
  handle_mouse(window_width, window_height);
  PanelActions a;
  if (panel_hidden_)
    draw_hidden_panel_hint(panel_status());
  else
    a = draw_panel(controls_, text_, panel_status(), window_height);
  handle_keys(a);
  if (scene_) {
    const glm::vec2 area_min(panel_width(), 0.0f), area_size(float(window_width) - panel_width(), float(window_height));
    const glm::vec2 size(float(scene_->camera.camera.width), float(scene_->camera.camera.height));
    if (area_size != last_area_size_ && last_area_size_ != glm::vec2(0.0f)) {
      if (viewport_fitted_) viewport_.fit(area_min, area_size, size);
      else viewport_.offset = glm::floor(viewport_.offset + 0.5f * (area_size - last_area_size_));
    }
    last_area_size_ = area_size;
    if (a.fit) {
      viewport_.fit(area_min, area_size, size);
      viewport_fitted_ = true;
    }
    if (a.one_to_one) {
      viewport_.one_to_one(area_min, area_size, size);
      viewport_fitted_ = false;
    }
  }
  if (a.export_exr) {
    const std::string error = export_exr(text_.export_path, 0);
    report(error.empty() ? "writing " + std::string(text_.export_path) + " ..." : error, !error.empty());
  }
  if (a.save_png) {
    const std::string error = save_png(text_.png_path);
    report(error.empty() ? "writing " + std::string(text_.png_path) + " ..." : error, !error.empty());
  }
  if (a.load_reference) {
    const std::string error = load_reference(text_.reference_path);
    if (!error.empty()) report(error, true);
  }
  if (!a.open_scene.empty()) {
    const std::string error = open_scene(a.open_scene);
    if (!error.empty()) report(error, true);
  }
  apply_controls();
}

void ViewerApp::warm_up(int window_width, int window_height) {
  image_.warm_up(window_width, window_height);
  image_.reserve("beauty", options_.width, options_.height, 4);
}

void ViewerApp::poll_loading(int window_width, int window_height) {
  if (!loader_.joinable() || !load_done_.load()) return;
  loader_.join();
  if (!load_error_.empty()) {
    // The first scene failing ends the viewer; a later one keeps the scene on screen.
    if (!scene_) fail("fdof-view: error: " + load_error_, 2);
    else report("could not open the scene: " + load_error_, true);  // the error names the file
    return;
  }
  // The old scene's worker is joined before the scene it renders goes.
  session_.reset();
  shown_.reset();
  hover_.reset();  // a pixel of the scene before
  uploaded_.clear();
  overlay_serial_ = 0;
  started_.reset();
  loaded_ = std::move(incoming_);
  scene_ = loaded_.get();
  reference_.reset();  // of another scene, perhaps another size
  reference_path_.clear();
  for (const ViewInfo& v : kViews)  // the old scene's: none is drawn until the new one's first pass
    if (std::string_view(v.layer) != "beauty") image_.remove(v.layer);
  history_ = ErrorHistory();
  options_.scene = loading_path_;
  scene_name_ = std::filesystem::path(options_.scene).stem().string();
  std::snprintf(text_.export_path, sizeof text_.export_path, "out/%s.exr", scene_name_.c_str());
  std::snprintf(text_.png_path, sizeof text_.png_path, "out/%s.png", scene_name_.c_str());
  std::snprintf(text_.scene_path, sizeof text_.scene_path, "%s", options_.scene.c_str());
  remember_recent(controls_, options_.scene);
  const ResolvedCamera& cam = scene_->camera;
  controls_.focus_m = cam.lens.focus_distance;
  controls_.fstop = cam.fstop > 0.0f ? cam.fstop : kDefaultFstop;
  controls_.pinhole = cam.lens.aperture_diameter <= 0.0f;
  viewport_.fit(glm::vec2(panel_width(), 0.0f), glm::vec2(float(window_width) - panel_width(), float(window_height)),
                glm::vec2(float(cam.camera.width), float(cam.camera.height)));
  viewport_fitted_ = true;
  session_ = std::make_unique<RenderSession>(*scene_->context);
  apply_controls();
  image_.reserve("beauty", cam.camera.width, cam.camera.height, 4);  // nothing if warm_up's size
  if (message_.rfind("loading ", 0) == 0) {  // in place of "loading ..."
    // A scene that opened with warnings says so where the eye is (they were only in a closed
    // section at the panel's foot: a file whose faces pointed nowhere read as "opened").
    std::lock_guard<std::mutex> lock(g_warnings_mutex);
    const size_t n = g_warnings.size() - std::min(warnings_before_load_, g_warnings.size());
    if (n == 0)
      report("opened " + options_.scene, false);
    else
      report("opened " + options_.scene + " with " + std::to_string(n) + (n == 1 ? " warning: " : " warnings (under \"warnings\"), the first: ") +
                 g_warnings[warnings_before_load_],
             true);
  }
}

void ViewerApp::poll_snapshot() {
  if (!session_) return;
  std::optional<Snapshot> s = session_->take_snapshot();
  // A snapshot of an older generation (a first image let finish during a drag) is shown if it
  // is newer than what is on screen; the status then says the render is restarting.
  if (!s || (s->generation != session_->generation() && shown_ && s->generation <= shown_->generation)) return;
  shown_ = std::make_shared<const Snapshot>(std::move(*s));
  ++shown_serial_;
  if (reference_) {
    reference_errors_ = compare_to_reference(shown_->result.beauty, *reference_);
    history_.add(shown_->generation, shown_->seconds, reference_errors_.relmse);
  } else if (shown_->method == Method::fourier) {
    history_.add(shown_->generation, shown_->seconds, shown_->target_error);
  }
}

std::string ViewerApp::load_reference(const std::string& path) {
  if (!scene_) return "the scene is still loading";
  if (path.empty())
    return "reference: no file named: type the path of an EXR of the render's size in the field beside Reference";
  try {
    reference_ = read_reference(path, scene_->camera.camera.width, scene_->camera.camera.height, &reference_settings_);
  } catch (const std::exception& e) {
    return e.what();
  }
  reference_path_ = path;
  history_ = ErrorHistory();
  uploaded_.erase("difference");
  uploaded_.erase("relerror");
  if (shown_) {
    reference_errors_ = compare_to_reference(shown_->result.beauty, *reference_);
    history_.add(shown_->generation, shown_->seconds, reference_errors_.relmse);
  }
  report("reference " + path, false);
  return "";
}

void ViewerApp::upload_current_layer() {
  // Only the layer on screen is uploaded, and only once per snapshot: each is megabytes.
  if (!shown_) return;
  const std::string layer = kViews[std::clamp(controls_.view, 0, kViewCount - 1)].layer;
  uint64_t& serial = uploaded_[layer];
  if (serial == shown_serial_) return;
  if (layer == "beauty") image_.upload(layer, shown_->result.beauty);
  if (layer == "depth") image_.upload(layer, shown_->result.depth);
  if (shown_->maps) {
    const auto it = shown_->maps->find(layer);
    if (it != shown_->maps->end()) image_.upload(layer, it->second.image);
  }
  if (reference_ && layer == "difference") image_.upload(layer, reference_errors_.difference.image);
  if (reference_ && layer == "relerror") image_.upload(layer, reference_errors_.relative.image);
  // A view with no data in this snapshot (a map of another method, or of the scene before)
  // shows nothing rather than the texture it had.
  if (layer != "beauty" && layer != "depth" && !shown_map()) image_.remove(layer);
  serial = shown_serial_;
}

bool ViewerApp::wants_frame() const {
  if (loader_.joinable()) return true;  // a scene is loading: poll it
  if (!scene_ || (script_ && !script_->done()) || !writes_.empty()) return true;
  if (session_ && session_->has_snapshot()) return true;
  const auto it = uploaded_.find(kViews[std::clamp(controls_.view, 0, kViewCount - 1)].layer);
  return shown_ && (it == uploaded_.end() || it->second != shown_serial_);
}

void ViewerApp::start_write(const std::string& path, int script_line, std::function<void()> write) {
  Write w;
  w.path = path;
  w.script_line = script_line;
  w.error = std::async(std::launch::async, [path, write = std::move(write)]() -> std::string {
    lower_thread_priority();
    try {
      make_parent_folder(path);
      write();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  });
  writes_.push_back(std::move(w));
}

void ViewerApp::poll_writes(bool wait) {
  for (size_t i = 0; i < writes_.size();) {
    Write& w = writes_[i];
    if (!wait && w.error.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      ++i;
      continue;
    }
    const std::string error = w.error.get();
    if (!error.empty() && w.script_line > 0) fail(script_error(script_->file(), w.script_line, error), 2);
    else if (w.script_line == 0) report(error.empty() ? "wrote " + w.path : error, !error.empty());
    writes_.erase(writes_.begin() + std::ptrdiff_t(i));
  }
}

int ViewerApp::finish() {
  poll_writes(true);
  return exit_code_.value_or(0);
}

void ViewerApp::handle_mouse(int window_width, int window_height) {
  // The last pixel read stays in the panel, dimmed, when the cursor leaves the image: its lines
  // going away moved every control below them under the cursor.
  hover_live_ = false;
  if (!scene_) {
    hover_.reset();
    return;
  }
  const ImGuiIO& io = ImGui::GetIO();
  const glm::vec2 mouse(io.MousePos.x, io.MousePos.y);
  const bool in_window = mouse.x >= 0 && mouse.y >= 0 && mouse.x < float(window_width) && mouse.y < float(window_height);
  if (io.WantCaptureMouse || !in_window) return;
  if (io.MouseWheel != 0.0f) {
    const float zoom = std::clamp(viewport_.zoom * std::pow(1.25f, io.MouseWheel), 1.0f / 64.0f, 64.0f);
    viewport_.zoom_about(mouse, zoom / viewport_.zoom);
    viewport_fitted_ = false;
  }
  if (ImGui::IsMouseDown(ImGuiMouseButton_Right) || ImGui::IsMouseDown(ImGuiMouseButton_Middle)) {
    viewport_.offset += glm::vec2(io.MouseDelta.x, io.MouseDelta.y);
    if (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f) viewport_fitted_ = false;
  }
  const glm::vec2 p = glm::floor(viewport_.to_image(mouse));
  const int x = int(p.x), y = int(p.y);
  const bool on_image = p.x >= 0 && p.y >= 0 && x < scene_->camera.camera.width && y < scene_->camera.camera.height;
  if (on_image && shown_) {
    HoverInfo h;
    h.x = x;
    h.y = y;
    for (int c = 0; c < 4; ++c) h.rgba[c] = shown_->result.beauty.at(x, y, c);
    h.depth = shown_->result.depth.at(x, y, 0);
    if (shown_->maps)
      for (const ViewInfo& v : kViews)
        if (const auto it = shown_->maps->find(v.layer); it != shown_->maps->end())
          h.maps.push_back({v.name, it->second.image.at(x, y, 0)});
    if (reference_) {
      h.maps.push_back({"difference", reference_errors_.difference.image.at(x, y, 0)});
      h.maps.push_back({"relerror", reference_errors_.relative.image.at(x, y, 0)});
    }
    hover_ = h;
    hover_live_ = true;
  }
  // On the depth view, dragging with the left button moves the focus: up = farther, 1% per
  // window pixel, within the depth range of the scene, from the focus it had.
  const bool depth_view = std::string_view(kViews[std::clamp(controls_.view, 0, kViewCount - 1)].name) == "depth";
  constexpr float kDragPixels = 2.0f;
  if (depth_view && ImGui::IsMouseDragging(ImGuiMouseButton_Left, kDragPixels)) {
    if (io.MouseDelta.y != 0.0f)
      controls_.focus_m = std::clamp(controls_.focus_m * std::exp(-0.01f * io.MouseDelta.y), scene_->near_depth_m,
                                     scene_->far_depth_m);
    return;
  }
  // A click focuses on the surface under the cursor: at the press, but on the depth view at the
  // release of a press that did not drag (a drag there must start from the focus it had).
  // (A press ImGui took, one that closed a popup say, is no click on the image.)
  const bool click = depth_view ? ImGui::IsMouseReleased(ImGuiMouseButton_Left) &&
                                      !io.MouseDownOwned[ImGuiMouseButton_Left] &&
                                      io.MouseDragMaxDistanceSqr[ImGuiMouseButton_Left] < kDragPixels * kDragPixels
                                : ImGui::IsMouseClicked(ImGuiMouseButton_Left);
  if (click) {
    if (!on_image) {
      report("click on the image to focus on a surface", false);
      return;
    }
    const std::string error = focus_at(x, y);
    if (!error.empty()) report(error, true);
  }
}

void ViewerApp::handle_keys(PanelActions& a) {
  // Shortcuts act on the image, not while a text field or slider has the keyboard. ImGui 1.86
  // indexes keys by the GLFW backend's key codes.
  std::vector<std::pair<int, bool>> pressed;
  pressed.swap(pressed_keys_);
  if (ImGui::GetIO().WantCaptureKeyboard) return;
  for (const auto& [key, ctrl] : pressed)
    for (const Shortcut& s : shortcuts()) {
      if (s.key != key || s.ctrl != ctrl) continue;  // Ctrl+V, a paste, is not V
      switch (s.action) {
        case ShortcutAction::fit: a.fit = true; break;
        case ShortcutAction::one_to_one: a.one_to_one = true; break;
        case ShortcutAction::next_view: controls_.view = (controls_.view + 1) % kViewCount; break;
        case ShortcutAction::previous_view: controls_.view = (controls_.view + kViewCount - 1) % kViewCount; break;
        case ShortcutAction::overlay: controls_.sample_overlay = !controls_.sample_overlay; break;
        case ShortcutAction::export_exr: a.export_exr = true; break;
        case ShortcutAction::save_png: a.save_png = true; break;
        case ShortcutAction::exposure_up: controls_.exposure_ev = std::min(controls_.exposure_ev + 0.5f, kMaxExposureEv); break;
        case ShortcutAction::exposure_down: controls_.exposure_ev = std::max(controls_.exposure_ev - 0.5f, -kMaxExposureEv); break;
        case ShortcutAction::panel: panel_hidden_ = !panel_hidden_; break;
      }
    }
}

ViewerApp::RenderKey ViewerApp::render_key() const {
  RenderKey k;
  k.focus = controls_.focus_m;
  k.aperture = controls_.pinhole ? 0.0f : aperture_from_fstop(scene_->camera.scene_camera.yfov, controls_.fstop);
  k.rotation = controls_.blades ? controls_.blade_rotation_deg : 0.0f;
  k.blades = controls_.blades;
  k.bounces = controls_.bounces;
  k.seed = controls_.seed;
  k.method = controls_.method;
  k.target_error = controls_.method == Method::fourier ? controls_.target_error : 0.0f;
  k.max_image_spp = controls_.method == Method::fourier ? controls_.max_image_spp : 0.0f;
  k.max_lens_spp = controls_.method == Method::fourier ? controls_.max_lens_spp : 0;
  k.refinement = controls_.method == Method::fourier && controls_.refinement;
  return k;
}

RenderRequest ViewerApp::make_request() const {
  const RenderKey k = render_key();
  const ResolvedCamera& cam = scene_->camera;
  LensSettings lens;
  lens.focus_distance = k.focus;
  lens.aperture_diameter = k.aperture;
  lens.blades = k.blades;
  lens.blade_rotation = k.rotation;
  RenderRequest r;
  r.camera = make_camera(cam.scene_camera, cam.camera.width, cam.camera.height, lens);
  r.params.width = cam.camera.width;
  r.params.height = cam.camera.height;
  r.params.spp = controls_.max_spp;
  r.params.bounces = k.bounces;
  r.params.seed = uint64_t(k.seed);
  r.params.threads = 0;
  r.method = k.method;
  r.fourier.analysis.target_error = controls_.target_error;
  r.fourier.analysis.max_image_spp = controls_.max_image_spp;
  r.fourier.analysis.max_lens_spp = controls_.max_lens_spp;
  r.fourier.refinement.enabled = controls_.refinement;
  RenderMetadata& m = r.metadata;
  m.scene = options_.scene;
  m.method = k.method == Method::fourier ? "fourier" : "stratified";
  m.focus_distance = k.focus;
  m.aperture_diameter = k.aperture;
  m.fstop = controls_.pinhole ? 0.0f : controls_.fstop;
  m.blades = k.blades;
  m.blade_rotation = k.rotation;
  m.seed = r.params.seed;
  m.bounces = k.bounces;
  add_method_settings(m, m.method, r.fourier.analysis, 0, 0, 0, 0.0, 0, r.fourier.refinement.enabled,
                      r.fourier.neyman_noise_samples);
  return r;
}

void ViewerApp::apply_controls() {
  if (!session_) return;
  const RenderKey key = render_key();
  if (!started_ || key != *started_) {
    session_->restart(make_request());
    started_ = key;
    started_max_spp_ = controls_.max_spp;
  } else if (controls_.max_spp != started_max_spp_) {
    session_->set_max_spp(controls_.max_spp);
    started_max_spp_ = controls_.max_spp;
  }
}

std::string ViewerApp::focus_at(int x, int y) {
  if (!scene_) return "the scene is still loading";
  const Camera& c = scene_->camera.camera;
  if (x < 0 || y < 0 || x >= c.width || y >= c.height)
    return "pixel " + std::to_string(x) + "," + std::to_string(y) + " is outside the " + std::to_string(c.width) + "x" +
           std::to_string(c.height) + " image";
  const std::optional<float> z =
      depth_at_pixel(*scene_->context, make_request().camera, glm::vec2(float(x) + 0.5f, float(y) + 0.5f));
  if (!z) return "no surface at pixel " + std::to_string(x) + "," + std::to_string(y);
  controls_.focus_m = *z;
  report(format("focus %.4g m (surface at pixel %.0f, %.0f)", double(*z), double(x), double(y)), false);
  return "";
}

std::string ViewerApp::set_parameter(const std::string& key, double value) {
  const float v = float(value);
  if (key == "focus") {
    controls_.focus_m = v;
  } else if (key == "fstop") {
    controls_.fstop = v;
    controls_.pinhole = false;
  } else if (key == "aperture") {
    controls_.pinhole = v <= 0.0f;
    if (v > 0.0f) controls_.fstop = focal_length_from_yfov(scene_->camera.scene_camera.yfov) / v;
  } else if (key == "blades") {
    controls_.blades = int(value);
  } else if (key == "rotation") {
    controls_.blade_rotation_deg = v;
  } else if (key == "bounces") {
    controls_.bounces = int(value);
  } else if (key == "spp") {
    controls_.max_spp = int(value);
  } else if (key == "seed") {
    controls_.seed = int(value);
  } else if (key == "exposure") {
    controls_.exposure_ev = v;
  } else if (key == "target-error") {
    controls_.target_error = v;
  } else if (key == "max-image-spp") {
    controls_.max_image_spp = v;
  } else if (key == "max-lens-spp") {
    controls_.max_lens_spp = int(value);
  } else if (key == "overlay") {
    controls_.sample_overlay = value != 0.0;
  } else if (key == "refinement") {
    controls_.refinement = value != 0.0;
  } else {
    return "unknown parameter '" + key + "'";
  }
  return "";
}

std::string ViewerApp::set_view(const std::string& name) {
  const int i = find_view(name);
  if (i < 0) return "unknown view '" + name + "'";
  controls_.view = i;
  return "";
}

std::string ViewerApp::set_method(const std::string& name) {
  const std::optional<Method> m = method_from_name(name);
  if (!m || !viewer_supports(*m)) return "the viewer renders with stratified or fourier, not '" + name + "'";
  controls_.method = *m;
  return "";
}

std::string ViewerApp::click(int x, int y) { return focus_at(x, y); }

bool ViewerApp::passes_reached(int passes) {
  if (loader_.joinable()) return false;  // a scene being opened: its passes have not begun
  if (!session_ || !shown_ || shown_->generation != session_->generation()) return false;
  // Against the budget now, not the snapshot's `finished`: the budget may have grown since.
  if (shown_->method == Method::fourier) return shown_->passes >= passes || shown_->finished;
  return shown_->passes >= passes || shown_->spp >= controls_.max_spp;
}

std::string ViewerApp::screenshot(const std::string& path, int line) {
  pending_screenshot_ = path;
  pending_screenshot_line_ = line;
  return "";
}

std::string ViewerApp::export_exr(const std::string& path, int script_line) {
  if (!shown_) return "nothing rendered yet";
  std::shared_ptr<const Snapshot> shot = shown_;
  start_write(path, script_line,
              [path, shot] { write_exr(path, make_render_exr(shot->result, shot->metadata, shot->extra_layers())); });
  return "";
}

std::string ViewerApp::save_png(const std::string& path) {
  upload_current_layer();
  int width = 0, height = 0;
  auto rgb = std::make_shared<std::vector<unsigned char>>(image_.render_native(draw_settings(), width, height));
  if (rgb->empty()) return "nothing rendered yet";
  start_write(path, 0, [path, width, height, rgb] { write_png_bytes(path, width, height, 3, rgb->data()); });
  return "";
}

void ViewerApp::draw(int window_width, int window_height) {
  upload_current_layer();
  if (!shown_) return;
  image_.draw(draw_settings(), viewport_, window_width, window_height);
  if (controls_.sample_overlay && shown_->sample_positions && shown_->sample_lens_counts) {
    if (overlay_serial_ != shown_serial_) {
      image_.upload_samples(*shown_->sample_positions, *shown_->sample_lens_counts);
      overlay_serial_ = shown_serial_;
    }
    image_.draw_samples(viewport_, window_width, window_height);
  }
}

void ViewerApp::after_draw(int framebuffer_width, int framebuffer_height) {
  if (pending_screenshot_.empty()) return;
  const std::string path = std::move(pending_screenshot_);
  pending_screenshot_.clear();
  auto rgb = std::make_shared<std::vector<unsigned char>>(read_window_rgb(framebuffer_width, framebuffer_height));
  const int w = framebuffer_width, h = framebuffer_height;
  start_write(path, pending_screenshot_line_, [path, w, h, rgb] { write_png_bytes(path, w, h, 3, rgb->data()); });
}

DrawSettings ViewerApp::draw_settings() const {
  const ViewInfo& v = kViews[std::clamp(controls_.view, 0, kViewCount - 1)];
  DrawSettings s;
  s.layer = v.layer;
  s.kind = v.kind;
  s.exposure_ev = controls_.exposure_ev;
  s.tonemap = controls_.tonemap;
  s.log_scale = v.log_scale;
  if (shown_ && std::string_view(v.layer) == "depth") {
    s.range_min = shown_->depth_min;
    s.range_max = std::max(shown_->depth_max, shown_->depth_min * 1.0001f);
  } else if (const MapLayer* m = shown_map()) {
    s.range_min = m->min;
    s.range_max = m->max;
  } else if (v.kind == ViewKind::scalar) {
    s.range_min = s.range_max = 0.0f;  // no data for this view (the legend says so)
  }
  return s;
}

std::string ViewerApp::no_data_reason() const {
  const std::string_view layer = kViews[std::clamp(controls_.view, 0, kViewCount - 1)].layer;
  if (layer == "difference" || layer == "relerror")
    return reference_ ? "the first pass is rendering" : "load a reference EXR (files, below) to compare against";
  if (!shown_) return "the first pass is rendering";
  if (shown_->method != Method::fourier) return "the analysis maps come with method fourier";
  return "the analysis is running";
}

const MapLayer* ViewerApp::shown_map() const {
  const std::string_view layer = kViews[std::clamp(controls_.view, 0, kViewCount - 1)].layer;
  if (!shown_) return nullptr;
  if (layer == "difference" || layer == "relerror") {
    if (!reference_) return nullptr;
    return layer == "difference" ? &reference_errors_.difference : &reference_errors_.relative;
  }
  if (shown_->maps) {
    const auto it = shown_->maps->find(std::string(layer));
    if (it != shown_->maps->end()) return &it->second;
  }
  return nullptr;
}

PanelStatus ViewerApp::panel_status() const {
  PanelStatus s;
  s.scene = options_.scene;
  s.loading = scene_ == nullptr;
  if (scene_) {
    s.width = scene_->camera.camera.width;
    s.height = scene_->camera.camera.height;
    s.focal_length_m = focal_length_from_yfov(scene_->camera.scene_camera.yfov);
    s.focus_min_m = scene_->near_depth_m;
    s.focus_max_m = scene_->far_depth_m;
  }
  s.shown = shown_.get();
  s.generation = session_ ? session_->generation() : 0;
  s.hover = hover_;
  s.hover_live = hover_live_;
  s.zoom = viewport_.zoom;
  s.colormap_texture = image_.colormap_texture();
  constexpr double kMessageSeconds = 10.0, kErrorSeconds = 30.0;
  const double message_age = std::chrono::duration<double>(std::chrono::steady_clock::now() - message_time_).count();
  if (message_age < (message_is_error_ ? kErrorSeconds : kMessageSeconds)) {
    s.message = message_;
    s.message_is_error = message_is_error_;
  }
  s.worker_error = session_ ? session_->error() : "";
  s.max_spp = controls_.max_spp;
  const DrawSettings d = draw_settings();
  s.range_min = d.range_min;
  s.range_max = d.range_max;
  if (const MapLayer* m = shown_map()) s.range_note = m->note;
  s.no_data_reason = no_data_reason();
  s.overlay_max_lens =
      controls_.sample_overlay && shown_ && shown_->sample_positions ? float(image_.samples_max_lens()) : 0.0f;
  if (shown_ && history_.generation == shown_->generation) s.error_history = &history_.error;
  s.error_is_relmse = reference_.has_value();
  s.reference = reference_path_;
  s.reference_relmse = reference_ && shown_ ? reference_errors_.relmse : -1.0;
  s.reference_mismatch = reference_ && shown_ ? reference_mismatch(reference_settings_, shown_->metadata) : "";
  std::lock_guard<std::mutex> lock(g_warnings_mutex);
  s.warnings = g_warnings;
  return s;
}

void ViewerApp::report(const std::string& message, bool error) {
  message_ = message;
  message_is_error_ = error;
  message_time_ = std::chrono::steady_clock::now();
}

void ViewerApp::fail(const std::string& message, int code) {
  std::fprintf(stderr, "%s\n", message.c_str());
  exit_code_ = code;
}

}  // namespace fdof::view
