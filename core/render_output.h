// What a render writes: the multi-layer EXR (beauty, Z, N, albedo, plus any extra layers a
// method adds), its tone-mapped PNG preview and the --stats JSON. The viewer's export writes
// the same file through the same function.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/analysis.h"
#include "core/exr_io.h"
#include "core/render.h"
#include "core/setup.h"

namespace fdof {

struct RenderMetadata {
  std::string scene;         // scene path
  std::string method;        // "stratified", ...
  float focus_distance = 0;  // metres
  float aperture_diameter = 0;  // metres
  float fstop = 0;
  int blades = 0;
  float blade_rotation = 0;  // degrees
  uint64_t seed = 0;
  int bounces = 1;
  float target_error = 0;  // fourier: the final pass's target error (0 = not written)
  // The method's own settings that made the image, written as attributes of these names (e.g.
  // fourier's grid, maxImageSpp, maxLensSpp, a budget), so that the header says how to
  // render it again.
  std::map<std::string, ExrAttribute> method_settings;
};

// The method's own settings, for RenderMetadata::method_settings: fourier's analysis (grid, N_s,
// N_l), whether its refinement was on (core/jump_refinement.h) and whether its noise term's lens
// samples were shared out by Neyman's allocation (core/adaptive.h), adaptive-lens's pilot and
// cap, blur's largest radius, and a budget where one was given (0: none). The arguments of the
// other methods are ignored.
void add_method_settings(RenderMetadata& meta, const std::string& method, const AnalysisParams& analysis, int pilot_spp,
                         int max_spp, int max_blur_radius, double time_budget_seconds, uint64_t ray_budget,
                         bool refinement, bool neyman_noise_samples);

// The metadata of a render of `scene_path` through a resolved camera with these parameters.
RenderMetadata make_render_metadata(const std::string& scene_path, const std::string& method, const ResolvedCamera& camera,
                                    const RenderParams& params);

// Extra single-channel layers, e.g. {"coc.Y", image}.
struct ExtraLayer {
  std::string name;
  Image image;
};

ExrFile make_render_exr(const RenderResult& result, const RenderMetadata& meta,
                        const std::vector<ExtraLayer>& extra = {});
std::string render_stats_json(const RenderStats& stats);

// Whether the lens has an f-number to report: a pinhole's is infinite, not 0 (f/0 would be an
// infinitely wide lens). EXR headers leave `fstop` out for a pinhole, JSON writes null.
inline bool has_f_number(float aperture_diameter_m, float fstop) { return aperture_diameter_m > 0.0f && fstop > 0.0f; }
// "aperture 0.0123 m (f/2.8)", or "pinhole (aperture 0 m)".
// A bladed aperture adds its blades and their rotation: "aperture 0.0123 m (f/2.8, 6 blades at 0 deg)".
std::string describe_aperture(float aperture_diameter_m, float fstop, int blades = 0, float blade_rotation_deg = 0.0f);
// Writes text to path atomically.
void write_text_file(const std::string& path, const std::string& text);

// A linear RGB image of the beauty (first three channels of an RGBA image).
Image beauty_rgb(const Image& rgba);

}  // namespace fdof
