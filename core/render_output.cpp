#include "core/render_output.h"

#include <cerrno>
#include <cstring>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/memory.h"

namespace fdof {

ExrFile make_render_exr(const RenderResult& result, const RenderMetadata& meta, const std::vector<ExtraLayer>& extra) {
  ExrFile file;
  file.width = result.beauty.width;
  file.height = result.beauty.height;
  file.add_image(result.beauty, {"R", "G", "B", "A"});
  file.add_image(result.depth, {"Z"});
  file.add_image(result.normal, {"N.X", "N.Y", "N.Z"});
  file.add_image(result.albedo, {"albedo.R", "albedo.G", "albedo.B"});
  for (const ExtraLayer& layer : extra) file.add_image(layer.image, {layer.name});
  const RenderStats& s = result.stats;
  file.attributes["renderTimeSeconds"] = float(s.total_seconds);
  file.attributes["method"] = meta.method;
  // Samples per pixel, for the methods that have one count for every pixel (not fourier's).
  if (s.spp > 0) file.attributes["spp"] = s.spp;
  file.attributes["primaryRays"] = double(s.rays.camera);
  file.attributes["imageSamples"] = double(s.image_samples);
  file.attributes["shadowRays"] = double(s.rays.shadow);
  file.attributes["bounceRays"] = double(s.rays.bounce);
  file.attributes["focusDistance"] = meta.focus_distance;
  file.attributes["apertureDiameter"] = meta.aperture_diameter;
  if (has_f_number(meta.aperture_diameter, meta.fstop)) file.attributes["fstop"] = meta.fstop;
  file.attributes["blades"] = meta.blades;
  file.attributes["bladeRotation"] = meta.blade_rotation;
  file.attributes["seed"] = std::to_string(meta.seed);
  file.attributes["bounces"] = meta.bounces;
  file.attributes["scene"] = meta.scene;
  if (meta.target_error > 0) file.attributes["targetError"] = meta.target_error;
  for (const auto& [name, value] : meta.method_settings) file.attributes[name] = value;
  // Seconds per stage, e.g. analysisSeconds, traceSeconds, reconstructionSeconds.
  for (const StageTime& stage : s.stages) file.attributes[stage.name + "Seconds"] = float(stage.seconds);
  return file;
}

void add_method_settings(RenderMetadata& meta, const std::string& method, const AnalysisParams& analysis, int pilot_spp,
                         int max_spp, int max_blur_radius, double time_budget_seconds, uint64_t ray_budget,
                         bool refinement, bool neyman_noise_samples) {
  if (method == "fourier") {
    meta.method_settings["grid"] = analysis.grid;
    meta.method_settings["maxImageSpp"] = analysis.max_image_spp;
    meta.method_settings["maxLensSpp"] = analysis.max_lens_spp;
    meta.method_settings["refinement"] = refinement ? 1 : 0;
    meta.method_settings["neymanAllocation"] = neyman_noise_samples ? 1 : 0;
  }
  if (method == "adaptive-lens") {
    meta.method_settings["pilotSpp"] = pilot_spp;
    meta.method_settings["maxSpp"] = max_spp;
  }
  if (method == "blur") meta.method_settings["maxBlurRadius"] = max_blur_radius;
  if (time_budget_seconds > 0.0) meta.method_settings["timeBudgetSeconds"] = time_budget_seconds;
  if (ray_budget > 0) meta.method_settings["rayBudget"] = double(ray_budget);
}

RenderMetadata make_render_metadata(const std::string& scene_path, const std::string& method, const ResolvedCamera& camera,
                                    const RenderParams& params) {
  RenderMetadata meta;
  meta.scene = scene_path;
  meta.method = method;
  meta.focus_distance = camera.lens.focus_distance;
  meta.aperture_diameter = camera.lens.aperture_diameter;
  meta.fstop = camera.fstop;
  meta.blades = camera.lens.blades;
  meta.blade_rotation = camera.lens.blade_rotation;
  meta.seed = params.seed;
  meta.bounces = params.bounces;
  return meta;
}

std::string render_stats_json(const RenderStats& stats) {
  nlohmann::ordered_json j;
  j["method"] = stats.method;
  nlohmann::ordered_json seconds;
  seconds["total"] = stats.total_seconds;
  for (const StageTime& s : stats.stages) seconds[s.name] = s.seconds;
  j["seconds"] = seconds;
  j["primary_rays"] = stats.rays.camera;
  j["shadow_rays"] = stats.rays.shadow;
  j["bounce_rays"] = stats.rays.bounce;
  j["image_samples"] = stats.image_samples;
  j["spp"] = stats.spp;
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const StageTime& s : stats.stages) stages.push_back(s.name);
  j["stages"] = stages;
  if (!stats.analysis_stages.empty()) {
    // Which of the analysis's stages ran (a scene without textures has no texture stage, a
    // pinhole no lens stages), and their seconds, as `fdof analyze --stats` lists them.
    nlohmann::ordered_json analysis;
    for (const StageTime& s : stats.analysis_stages) analysis[s.name] = s.seconds;
    j["analysis_stages"] = analysis;
  }
  // The heap's memory in huge pages (core/memory.h): 0 with ordinary pages.
  j["heap_huge_page_bytes"] = heap_huge_page_bytes();
  return j.dump(2) + "\n";
}

std::string describe_aperture(float aperture_diameter_m, float fstop, int blades, float blade_rotation_deg) {
  char text[160];
  if (!has_f_number(aperture_diameter_m, fstop)) {
    std::snprintf(text, sizeof text, "pinhole (aperture 0 m)");
  } else if (blades >= 3) {
    std::snprintf(text, sizeof text, "aperture %.4g m (f/%.3g, %d blades at %.3g deg)", double(aperture_diameter_m), double(fstop),
                  blades, double(blade_rotation_deg));
  } else {
    std::snprintf(text, sizeof text, "aperture %.4g m (f/%.3g)", double(aperture_diameter_m), double(fstop));
  }
  return text;
}

void write_text_file(const std::string& path, const std::string& text) {
  write_atomically(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary);
    if (!out) {
      const int error_number = errno;
      throw InputError(path, "", std::string("cannot open for writing: ") + std::strerror(error_number));
    }
    out << text;
    out.close();
    if (!out) throw InputError(path, "", "write failed");
  });
}

Image beauty_rgb(const Image& rgba) {
  Image rgb(rgba.width, rgba.height, 3);
  for (size_t p = 0; p < rgba.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c) rgb.pixels[p * 3 + c] = rgba.pixels[p * size_t(rgba.channels) + size_t(c)];
  return rgb;
}

}  // namespace fdof
