#include "app/viewer/ui.h"

#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#include "app/viewer/views.h"

namespace fdof::view {
namespace {

// Not while the item is held: a slider's tooltip covered its value for the whole drag.
void tip(const char* text) {
  // Disabled controls too (the f-number of a pinhole says what it would do).
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled) && !ImGui::IsItemActive()) ImGui::SetTooltip("%s", text);
}

// The labels of a colour bar `width` wide, lo to hi: five (the quarters) where they fit side by
// side, else three, else the two ends, each centred on its place and kept inside the bar.
void bar_labels(float lo, float hi, bool log, float width) {
  const float gap = ImGui::CalcTextSize("  ").x;
  for (const int count : {5, 3, 2}) {
    char labels[5][32];
    float total = 0.0f;
    for (int i = 0; i < count; ++i) {
      const float t = float(i) / float(count - 1);
      const float v = log && lo > 0.0f ? lo * std::pow(hi / lo, t) : lo + t * (hi - lo);
      std::snprintf(labels[i], sizeof labels[i], "%.3g", double(v));
      total += ImGui::CalcTextSize(labels[i]).x + gap;
    }
    if (total > width && count > 2) continue;
    float next_free = 0.0f;  // where the last label ended, so that none overlaps it
    const float line_start = ImGui::GetCursorPosX();  // the bar's left edge, in the window's coordinates
    for (int i = 0; i < count; ++i) {
      const float t = float(i) / float(count - 1);
      const float w = ImGui::CalcTextSize(labels[i]).x;
      const float x = std::max(std::clamp(t * width - 0.5f * w, 0.0f, width - w), next_free);
      if (i > 0) ImGui::SameLine(line_start + x);
      ImGui::TextUnformatted(labels[i]);
      next_free = x + w + gap;
    }
    return;
  }
}

void lens_controls(ViewerControls& c, const PanelStatus& s) {
  ImGui::SliderFloat("focus", &c.focus_m, s.focus_min_m, s.focus_max_m, "%.4g m",
                     ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_NoRoundToFormat);
  tip("Focus distance along the view axis, metres (log scale).\n"
      "Left-click the image to focus on the surface under the cursor.\n"
      "Ctrl+click to type a value (beyond the scene's depth range too, up to 1e9 m).");
  ImGui::BeginDisabled(c.pinhole);
  ImGui::SliderFloat("f-number", &c.fstop, 0.5f, 64.0f, "f/%.2f",
                     ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_NoRoundToFormat);
  tip("Aperture as an f-number N: diameter = focal length / N.\nSmaller N = wider aperture = more blur.\n"
      "Ctrl+click to type a value, f/0.05 to f/10000.");
  ImGui::EndDisabled();
  keep_lens_valid(c, s.focus_min_m);
  ImGui::Checkbox("pinhole", &c.pinhole);
  tip("Zero aperture: everything in focus.");
  ImGui::SameLine();
  const float aperture_mm = c.pinhole || c.fstop <= 0.0f ? 0.0f : 1000.0f * s.focal_length_m / c.fstop;
  ImGui::TextDisabled("A = %.3g mm, F = %.3g mm", double(aperture_mm), double(1000.0f * s.focal_length_m));
  tip("Aperture diameter and focal length (24 mm sensor height).");

  const char* blade_names[] = {"disk", "3", "4", "5", "6", "7", "8", "9", "10", "11", "12"};
  int blade_item = c.blades == 0 ? 0 : std::clamp(c.blades - 2, 1, 10);
  if (ImGui::Combo("blades", &blade_item, blade_names, IM_ARRAYSIZE(blade_names))) c.blades = blade_item == 0 ? 0 : blade_item + 2;
  tip("Aperture shape: a disk or a regular polygon with this many blades\n(shapes the bokeh of out-of-focus highlights).");
  ImGui::BeginDisabled(c.blades == 0);
  ImGui::SliderFloat("rotation", &c.blade_rotation_deg, 0.0f, 360.0f, "%.0f deg");
  tip("Rotation of the polygonal aperture, degrees.");
  ImGui::EndDisabled();
}

void sampling_controls(ViewerControls& c) {
  const MethodLabel* current = nullptr;
  for (const MethodLabel& l : method_labels())
    if (l.method == c.method) current = &l;
  if (ImGui::BeginCombo("method", current ? current->name : "?")) {
    for (const MethodLabel& l : method_labels()) {
      if (!viewer_supports(l.method)) continue;
      if (ImGui::Selectable(l.name, l.method == c.method)) c.method = l.method;
      tip(l.description);
    }
    ImGui::EndCombo();
  }
  tip("fourier: the frequency analysis places image samples by bandwidth and lens samples by\n"
      "variance (the maps appear first, then passes of decreasing error).\n"
      "stratified: the same samples in every pixel, the baseline.");
  ImGui::SliderInt("bounces", &c.bounces, 0, 16, "%d", ImGuiSliderFlags_AlwaysClamp);
  tip("Indirect bounces per path; 0 = direct lighting only.");
  if (c.method == Method::fourier) {
    ImGui::SliderFloat("target error", &c.target_error, 0.005f, 0.8f, "%.3g",
                       ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_NoRoundToFormat);
    tip("Target relative error per pixel E: lens samples n_l = E^(-4/3) (sigma^2)^(2/3) (Eq. 6).\n"
        "Passes run from E between 1.6 and 2.3 down to this value, a factor sqrt(2) apart\n"
        "(1.6, 1.13, 0.8, ... 0.1 at E = 0.1).");
    c.target_error = std::clamp(c.target_error, 1e-4f, 1.0f);
    ImGui::SliderFloat("N_s", &c.max_image_spp, 0.25f, 64.0f, "%.2f spp",
                       ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_NoRoundToFormat);
    tip("N_s: image samples per pixel at most (the density map's upper clamp; the paper uses 4).\n"
        "Raise it for fine texture or edges at high resolution; Ctrl+click to type a value.");
    c.max_image_spp = std::clamp(c.max_image_spp, 1.0f / 256.0f, 64.0f);
    ImGui::SliderInt("N_l", &c.max_lens_spp, 1, 4096, "%d", ImGuiSliderFlags_Logarithmic);
    tip("N_l: lens samples per image sample at most (the lens map's upper clamp).\n"
        "It caps the work in strongly defocused, high-variance regions.");
    c.max_lens_spp = std::clamp(c.max_lens_spp, 1, 1 << 16);
    ImGui::Checkbox("refinement", &c.refinement);
    tip("From the passes at E <= 0.1 on, more image samples where neighbouring samples differ far\n"
        "more than their noise, or than the darker one where samples reached N_l: a defocused\n"
        "highlight's disk, an edge between sparse samples, which the analysis did not predict.\n"
        "Off: the paper's method alone.");
  } else {
    ImGui::SliderInt("max spp", &c.max_spp, 1, 65536, "%d", ImGuiSliderFlags_Logarithmic);
    tip("Sample budget per pixel. Passes add 1, 1, 2, 4, 8, ... samples until it is reached.\n"
        "Raising it continues the current render instead of restarting.");
    c.max_spp = std::clamp(c.max_spp, 1, 1 << 20);
  }
  ImGui::InputInt("seed", &c.seed);
  tip("Seed of every random choice: the same seed gives the same image.");
  c.seed = std::max(c.seed, 0);
}

void legend(const ViewInfo& view, const ViewerControls& c, const PanelStatus& s) {
  const Snapshot* shot = s.shown;
  if (!shot) {
    ImGui::TextDisabled("no depth map yet: the first pass is rendering");
    return;
  }
  if (shot->depth_max <= 0.0f) {
    ImGui::TextDisabled("no surface in view");
    return;
  }
  const float lo = shot->depth_min, hi = std::max(shot->depth_max, shot->depth_min * 1.0001f);
  const float width = ImGui::GetContentRegionAvail().x;
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImGui::Image((ImTextureID)(intptr_t)s.colormap_texture, ImVec2(width, 14.0f));
  tip(view.tooltip);
  // Focus distance marker: where the sharp plane sits in the depth range.
  if (c.focus_m >= lo && c.focus_m <= hi) {
    const float t = std::log(c.focus_m / lo) / std::log(hi / lo);
    const float x = origin.x + t * width;
    ImGui::GetWindowDrawList()->AddLine(ImVec2(x, origin.y - 2), ImVec2(x, origin.y + 16), IM_COL32(255, 255, 255, 255), 2.0f);
  }
  bar_labels(lo, hi, true, width);
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("metres, log scale; white line = focus distance; grey = no surface");
  if (c.focus_m > hi) ImGui::TextWrapped("focus %.4g m: beyond the farthest surface", double(c.focus_m));
  if (c.focus_m < lo) ImGui::TextWrapped("focus %.4g m: nearer than the nearest surface", double(c.focus_m));
  ImGui::PopStyleColor();
}

// The sample overlay's points: their colour is the lens samples per image sample.
void overlay_legend(const PanelStatus& s) {
  if (!(s.overlay_max_lens > 0.0f)) return;
  const float width = ImGui::GetContentRegionAvail().x;
  ImGui::Image((ImTextureID)(intptr_t)s.colormap_texture, ImVec2(width, 8.0f));
  tip("The overlay's points: each image sample coloured by its lens samples.");
  bar_labels(1.0f, std::max(s.overlay_max_lens, 1.0001f), true, width);
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("points: lens samples per image sample, log scale");
  ImGui::PopStyleColor();
}

// The colour bar of a scalar map other than depth, in its unit.
void map_legend(const ViewInfo& view, const PanelStatus& s) {
  if (!(s.range_max > s.range_min)) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
    ImGui::TextWrapped("no data: %s", s.no_data_reason.c_str());
    ImGui::PopStyleColor();
    return;
  }
  // A constant map has no scale to read: its one value, in its unit.
  if (s.range_note.rfind("every pixel", 0) == 0) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
    // "every pixel 1 sample", not "1 samples".
    const bool one_sample = s.range_note == "every pixel 1" && std::string_view(view.unit) == "samples";
    ImGui::TextWrapped("%s %s%s", s.range_note.c_str(), one_sample ? "sample" : view.unit,
                       view.log_scale ? " (log scale: grey = 0 or none)" : "");
    ImGui::PopStyleColor();
    return;
  }
  const float lo = s.range_min, hi = s.range_max;
  const float width = ImGui::GetContentRegionAvail().x;
  ImGui::Image((ImTextureID)(intptr_t)s.colormap_texture, ImVec2(width, 14.0f));
  tip(view.tooltip);
  const bool log_labels = view.log_scale && lo > 0.0f;
  bar_labels(lo, hi, log_labels, width);
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("%s%s%s", view.unit, *view.unit && log_labels ? ", " : "", log_labels ? "log scale; grey = 0 or none" : "");
  if (!s.range_note.empty()) ImGui::TextWrapped("%s", s.range_note.c_str());
  ImGui::PopStyleColor();
}

void inspector(const PanelStatus& s) {
  // Four lines until a pixel is read; then the last pixel's, so that the widgets below do not
  // jump when the cursor leaves the image.
  if (!s.hover) {
    for (const char* label : {"pixel", "RGB  ", "alpha", "depth"}) {
      ImGui::TextDisabled("%s  -", label);
      tip("Move the cursor over the image to read its values.");
    }
    return;
  }
  const HoverInfo& h = *s.hover;
  // The last pixel's values are dimmed, each line on its own: a colour pushed around the lines
  // dimmed their tooltips too.
  const ImVec4 ink = ImGui::GetStyleColorVec4(s.hover_live ? ImGuiCol_Text : ImGuiCol_TextDisabled);
  ImGui::TextColored(ink, "pixel  %d, %d", h.x, h.y);
  tip(s.hover_live ? "Image pixel under the cursor, (0,0) = top-left."
                   : "The last image pixel under the cursor, (0,0) = top-left: move the cursor over the image to read another.");
  ImGui::TextColored(ink, "RGB    %.4g  %.4g  %.4g", double(h.rgba[0]), double(h.rgba[1]), double(h.rgba[2]));
  tip("Linear radiance of the beauty image (before exposure).");
  ImGui::TextColored(ink, "alpha  %.3f", double(h.rgba[3]));
  tip("Fraction of the pixel's samples that hit geometry.");
  if (h.depth < 0.5f * kMissDepth)
    ImGui::TextColored(ink, "depth  %.4g m", double(h.depth));
  else
    ImGui::TextColored(ink, "depth  (no surface)");
  tip("Depth along the view axis through the lens centre at the pixel centre.");
  for (const auto& [name, value] : h.maps) {
    const int i = find_view(name);
    ImGui::TextColored(ink, "%-9s %.4g %s", name.c_str(), double(value), i >= 0 ? kViews[i].unit : "");
    if (i >= 0) tip(kViews[i].tooltip);
  }
}

void status_lines(const PanelStatus& s) {
  const Snapshot* shot = s.shown;
  if (s.loading) {
    ImGui::Text("loading %s ...", s.scene.c_str());
    return;
  }
  if (!shot) {
    ImGui::Text("rendering the first pass ...");
    return;
  }
  const bool current = shot->generation == s.generation;
  // Stratified: against the budget now, which may have changed since the snapshot.
  const bool done = shot->method == Method::fourier ? shot->finished : shot->spp >= s.max_spp;
  ImGui::Text("%s", !current ? "restarting (showing the previous render)" : done ? "done" : "rendering ...");
  tip("A lens or sampling change restarts the render; the old image stays until the first new pass.");
  if (shot->method == Method::fourier) {
    ImGui::Text("passes  %d   E %.3g", shot->passes, double(shot->target_error));
    tip("Adaptive passes done and the target error of the last one.");
    ImGui::Text("image samples  %llu", (unsigned long long)shot->image_samples);
    tip("Image-plane samples placed by the analysed density so far.");
  } else {
    ImGui::Text("passes  %d   spp %d", shot->passes, shot->spp);
  }
  ImGui::Text("primary rays  %llu", (unsigned long long)shot->primary_rays);
  tip("Camera rays traced, the depth map's included.");
  if (s.reference_relmse >= 0.0) {
    ImGui::Text("relMSE  %.4g against the reference", s.reference_relmse);
    tip("mean over pixels and channels of (x - y)^2 / (y^2 + 0.01), y the reference");
    if (!s.reference_mismatch.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.75f, 0.3f, 1.0f));
      ImGui::TextWrapped("%s", s.reference_mismatch.c_str());
      ImGui::PopStyleColor();
      tip("The reference's header holds the lens and bounces it was rendered with; this image's differ,\n"
          "so the error is mostly that difference, not this render's noise or bias.");
    }
  } else if (shot->method == Method::fourier) {
    ImGui::Text("estimated error  %.3g (the pass's target)", double(shot->target_error));
    tip("The relative error per pixel the last pass was allocated for (E); load a reference to measure it.");
  }
  if (s.error_history && s.error_history->size() >= 2) {
    std::vector<float> log_error;
    for (float e : *s.error_history) log_error.push_back(std::log10(std::max(e, 1e-12f)));
    ImGui::PlotLines("##error", log_error.data(), int(log_error.size()), 0,
                     s.error_is_relmse ? "log10 relMSE per pass" : "log10 target error per pass", FLT_MAX, FLT_MAX,
                     ImVec2(ImGui::GetContentRegionAvail().x, 60.0f));
    tip(s.error_is_relmse ? "relMSE against the loaded reference after each pass of this render, log scale."
                          : "The target error E of each pass of this render, log scale (an estimate: load a reference to measure).");
  }
  ImGui::Text("elapsed %.2f s   %.3g rays/s", shot->seconds,
              shot->seconds > 0.0 ? double(shot->primary_rays) / shot->seconds : 0.0);
  tip("Render time of this image so far (analysis or depth map, and passes) and primary rays per second.");
}

void file_actions(ViewerControls& c, PanelText& text, PanelActions& a) {
  if (ImGui::InputText("##scene", text.scene_path, sizeof text.scene_path, ImGuiInputTextFlags_EnterReturnsTrue))
    a.open_scene = text.scene_path;
  tip("A scene to open: glTF 2.0 (.gltf, .glb) or OBJ; Enter or Open loads it. Dropping a file on the window opens it too.");
  ImGui::SameLine();
  if (ImGui::Button("Open")) a.open_scene = text.scene_path;
  tip("Load the scene in the background; the current one stays until it is ready.");
  if (!c.recent.empty() && ImGui::BeginCombo("recent", "recent scenes")) {
    for (const std::string& r : c.recent)
      if (ImGui::Selectable(r.c_str())) a.open_scene = r;
    ImGui::EndCombo();
  }
  if (!c.recent.empty()) tip("Scenes opened before (kept between runs).");
  const bool reference_entered =
      ImGui::InputText("##reference", text.reference_path, sizeof text.reference_path, ImGuiInputTextFlags_EnterReturnsTrue);
  tip("A reference EXR of the same size (e.g. a long stratified render): the error against it shows in the status,\n"
      "the live plot and the difference and relerror views.");
  ImGui::SameLine();
  a.load_reference = ImGui::Button("Reference") || reference_entered;
  tip("Load the reference EXR named at the left.");
  ImGui::InputText("##exr", text.export_path, sizeof text.export_path);
  tip("Where Export EXR writes (the same multi-layer file `fdof render` writes).");
  ImGui::SameLine();
  a.export_exr = ImGui::Button("Export EXR");
  tip("Write the render on screen: beauty, Z, N, albedo, the lens metadata and, for fourier,\n"
      "every analysis map and samples.Y.");
  ImGui::InputText("##png", text.png_path, sizeof text.png_path);
  tip("Where Save PNG writes.");
  ImGui::SameLine();
  a.save_png = ImGui::Button("Save PNG");
  tip("Write the current view as shown (exposure, tone map, false colour) at the render's resolution,\n"
      "without the sample overlay.");
}

void help_lines() {
  for (const Shortcut& s : shortcuts()) ImGui::Text("%-8s %s", s.label, s.what);
  ImGui::TextWrapped("Mouse: left-click focuses on the surface under the cursor; on the depth view, drag up or "
                     "down to move the focus; scroll zooms about the cursor; right or middle drag pans.");
}

}  // namespace

const std::vector<Shortcut>& shortcuts() {
  static const std::vector<Shortcut> list = {
      {GLFW_KEY_F, "F", ShortcutAction::fit, "fit the image to the window"},
      {GLFW_KEY_1, "1", ShortcutAction::one_to_one, "one image pixel per screen pixel"},
      {GLFW_KEY_V, "V", ShortcutAction::next_view, "next view"},
      {GLFW_KEY_B, "B", ShortcutAction::previous_view, "previous view"},
      {GLFW_KEY_O, "O", ShortcutAction::overlay, "sample overlay on or off"},
      {GLFW_KEY_E, "Ctrl+E", ShortcutAction::export_exr, "export the EXR (files section)", true},
      {GLFW_KEY_P, "Ctrl+P", ShortcutAction::save_png, "save the view as PNG", true},
      {GLFW_KEY_EQUAL, "=", ShortcutAction::exposure_up, "exposure +0.5 EV"},
      {GLFW_KEY_MINUS, "-", ShortcutAction::exposure_down, "exposure -0.5 EV"},
      {GLFW_KEY_H, "H", ShortcutAction::panel, "hide or show this panel (small windows)"},
  };
  return list;
}

void draw_hidden_panel_hint(const PanelStatus& s) {
  ImGui::SetNextWindowPos(ImVec2(4.0f, 4.0f));
  ImGui::SetNextWindowBgAlpha(0.6f);
  ImGui::Begin("##hidden-panel", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoInputs |
                   ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoSavedSettings);
  ImGui::Text("H shows the panel");
  if (!s.message.empty()) ImGui::Text("%s", s.message.c_str());
  ImGui::End();
}

PanelActions draw_panel(ViewerControls& c, PanelText& text, const PanelStatus& s, int window_height) {
  PanelActions a;
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(kPanelWidth, float(window_height)));
  ImGui::SetNextWindowBgAlpha(1.0f);  // opaque: the image may pan underneath
  ImGui::Begin("fdof-view", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoScrollbar);
  // The file name only, on one line, so the controls below keep their place whatever the path.
  const std::string name = std::filesystem::path(s.scene).filename().string();
  ImGui::Text("%s  (%dx%d)", name.c_str(), s.width, s.height);
  tip(s.scene.c_str());
  // The last action's outcome and a failed render, in a footer under the controls, which scroll
  // above it: in sight whatever their scroll, and moving none of them (at the panel's top they
  // pushed the controls under the cursor down, and a scrolled panel hid them).
  const std::string failed = s.worker_error.empty() ? "" : "render failed: " + s.worker_error;
  const float wrap = ImGui::GetContentRegionAvail().x;
  float footer = 0.0f;
  for (const std::string* text : {&failed, &s.message})
    if (!text->empty()) footer += ImGui::CalcTextSize(text->c_str(), nullptr, false, wrap).y + ImGui::GetStyle().ItemSpacing.y;
  // Room for two lines whether or not a message shows: a footer that came and went resized the
  // controls' region, whose scroll then jumped by its height under the cursor.
  footer = std::max(footer, 2.0f * ImGui::GetTextLineHeightWithSpacing());
  footer += 2.0f * ImGui::GetStyle().ItemSpacing.y;  // the separator
  ImGui::BeginChild("##controls", ImVec2(0.0f, -footer));
  ImGui::PushItemWidth(-90.0f);
  if (ImGui::CollapsingHeader("lens", ImGuiTreeNodeFlags_DefaultOpen)) lens_controls(c, s);
  if (ImGui::CollapsingHeader("sampling", ImGuiTreeNodeFlags_DefaultOpen)) sampling_controls(c);
  if (ImGui::CollapsingHeader("view", ImGuiTreeNodeFlags_DefaultOpen)) {
    // Their own ID scope: "lens" is also the lens section's header, whose ID took the
    // button's clicks. Laid out as a flow, so that no label is cut at the panel's edge.
    ImGui::PushID("views");
    const ImGuiStyle& style = ImGui::GetStyle();
    const float right = ImGui::GetWindowContentRegionMax().x;
    for (int i = 0; i < kViewCount; ++i) {
      const float width = ImGui::GetFrameHeight() + style.ItemInnerSpacing.x + ImGui::CalcTextSize(kViews[i].name).x;
      if (i > 0) {
        ImGui::SameLine();
        if (ImGui::GetCursorPosX() + width > right) ImGui::NewLine();
      }
      ImGui::RadioButton(kViews[i].name, &c.view, i);
      tip(kViews[i].tooltip);
    }
    ImGui::PopID();
    const ViewInfo& view = kViews[std::clamp(c.view, 0, kViewCount - 1)];
    if (view.kind == ViewKind::colour) {
      ImGui::SliderFloat("exposure", &c.exposure_ev, -kMaxExposureEv, kMaxExposureEv, "%+.1f EV", ImGuiSliderFlags_AlwaysClamp);
      tip("Display brightness: the image is multiplied by 2^EV before encoding.");
      ImGui::Checkbox("filmic tone map", &c.tonemap);
      tip("ACES filmic curve instead of clipping at 1 (then sRGB).");
    } else if (std::string_view(view.layer) == "depth") {
      legend(view, c, s);
    } else {
      map_legend(view, s);
    }
    ImGui::Checkbox("sample overlay", &c.sample_overlay);
    tip("Method fourier: every image sample as a point on the view, coloured by its lens samples\n"
        "(false colour, log scale from 1 to the most any sample has). Zoom in to tell them apart.");
    overlay_legend(s);
    a.fit = ImGui::Button("Fit");
    tip("Zoom so the whole image fits the window.");
    ImGui::SameLine();
    a.one_to_one = ImGui::Button("1:1");
    tip("One image pixel per screen pixel.");
    ImGui::SameLine();
    ImGui::TextDisabled("zoom %.0f%%", double(100.0f * s.zoom));
    tip("Scroll over the image to zoom about the cursor; drag with the right or middle button to pan.");
  }
  if (ImGui::CollapsingHeader("status", ImGuiTreeNodeFlags_DefaultOpen)) status_lines(s);
  if (ImGui::CollapsingHeader("pixel", ImGuiTreeNodeFlags_DefaultOpen)) inspector(s);
  if (ImGui::CollapsingHeader("files", ImGuiTreeNodeFlags_DefaultOpen)) file_actions(c, text, a);
  if (ImGui::CollapsingHeader("help")) help_lines();
  if (!s.warnings.empty() && ImGui::CollapsingHeader(("warnings (" + std::to_string(s.warnings.size()) + ")###warnings").c_str())) {
    for (const std::string& w : s.warnings) ImGui::TextWrapped("%s", w.c_str());
  }
  ImGui::PopItemWidth();
  ImGui::EndChild();
  ImGui::Separator();
  const ImVec4 red(1, 0.4f, 0.4f, 1);
  if (!failed.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, red);
    ImGui::TextWrapped("%s", failed.c_str());
    ImGui::PopStyleColor();
  }
  if (!s.message.empty()) {
    if (s.message_is_error) ImGui::PushStyleColor(ImGuiCol_Text, red);
    ImGui::TextWrapped("%s", s.message.c_str());
    if (s.message_is_error) ImGui::PopStyleColor();
  }
  ImGui::End();
  return a;
}

}  // namespace fdof::view
