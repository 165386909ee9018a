#include "app/cli/commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

#include <unistd.h>

#include "app/cli/cli_util.h"
#include "app/cli/options.h"
#include "app/cli/validate_command.h"
#include <nlohmann/json.hpp>

#include "app/cli/compare_command.h"
#include "core/adaptive.h"
#include "core/adaptive_lens.h"
#include "core/blur_method.h"
#include "core/analysis.h"
#include "core/error.h"
#include "core/exr_io.h"
#include "core/metrics.h"
#include "core/render_output.h"

namespace fdof::cli {
namespace {

using Clock = std::chrono::steady_clock;


std::string png_path_for(const std::string& exr_path) {
  const size_t dot = exr_path.rfind('.');
  const size_t slash = exr_path.rfind('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return exr_path + ".png";
  return exr_path.substr(0, dot) + ".png";
}

void check_output_path(const std::string& flag, const std::string& path, const std::string& extension) {
  const bool ok = path.size() >= extension.size() &&
                  std::equal(extension.rbegin(), extension.rend(), path.rbegin(),
                             [](char a, char b) { return std::tolower((unsigned char)a) == std::tolower((unsigned char)b); });
  if (!ok) throw InputError(flag, path, "must end in " + extension);
  check_output_folder(flag, path);
}

}  // namespace

namespace {

std::string report_line(const std::string& method, const RenderResult& r, const Image& reference) {
  const Image rgb = beauty_rgb(r.beauty);
  return error_csv_row(method, r.stats.total_seconds, r.stats.rays.camera, measure_errors(rgb, reference));
}

// Stratified: passes double the sample count when a report is asked for, so that the error is
// logged at 1, 2, 4, ... spp.
RenderResult render_stratified_command(const RenderOptions& o, const SceneContext& context, const Camera& camera,
                                       const RenderParams& params, const Image& reference, std::string& report) {
  ProgressBar bar(o.quiet);
  StratifiedRender render(context, camera, params);
  int done = 0;
  while (done < params.spp) {
    const int pass = o.report_path.empty() ? params.spp : std::min(std::max(done, 1), params.spp - done);
    render.add_samples(pass, nullptr, [&](float f) { bar.update((float(done) + f * float(pass)) / float(params.spp)); });
    done = render.samples_done();
    if (!o.report_path.empty()) report += report_line(o.method, render.result(), reference);
  }
  bar.finish();
  return render.result();
}

// A budget alone renders as far as it allows; with a target error too, whichever comes first.
bool stops_at_target(const RenderOptions& o) {
  return o.target_error_given || (o.time_budget <= 0.0 && o.ray_budget == 0);
}

// Runs an error-controlled progressive render (fourier, adaptive-lens) pass by pass until it
// says it is finished, logging each pass to the report.
template <class Render>
void run_passes(Render& render, const RenderOptions& o, const Image& reference, std::string& report) {
  ProgressBar bar(o.quiet);
  while (!render.finished()) {
    const size_t pass = render.passes().size();
    render.run_pass(nullptr, [&](float f) { bar.update(std::min(1.0f, (float(pass) + f) / float(pass + 1))); });
    if (!o.report_path.empty()) report += report_line(o.method, render.result(), reference);
  }
  bar.finish();
}

// Fourier: the analysis, then progressive passes until the target error or a budget.
RenderResult render_fourier_command(const RenderOptions& o, const SceneContext& context, const Camera& camera,
                                    const RenderParams& params, const Image& reference, std::string& report,
                                    std::vector<ExtraLayer>& layers) {
  FourierParams fp;
  fp.analysis = o.analysis;
  fp.analysis.seed = params.seed;
  fp.analysis.threads = params.threads;
  fp.bounces = params.bounces;
  fp.time_budget = o.time_budget;
  fp.ray_budget = o.ray_budget;
  fp.stop_at_target = stops_at_target(o);
  fp.refinement.enabled = o.refinement;
  fp.neyman_noise_samples = o.neyman;
  FourierRender render(context, camera, fp);
  run_passes(render, o, reference, report);
  for (const auto& [name, image] : analysis_layers(render.maps()))
    if (std::string(name) != "Z") layers.push_back({name, *image});
  layers.push_back({"samples.Y", render.samples_per_pixel()});
  layers.push_back({"rays.Y", render.rays_per_pixel()});
  if (!o.quiet) {
    for (const FourierPass& p : render.passes())
      std::fprintf(stderr, "fdof: pass E %.4g: %.3f s, %llu image samples, %llu primary rays (all so far)\n", double(p.target_error),
                   p.seconds, (unsigned long long)p.image_samples, (unsigned long long)p.primary_rays);
  }
  return render.result();
}

// Adaptive lens: the pilot, then passes of halving E until the target error or a budget.
RenderResult render_adaptive_lens_command(const RenderOptions& o, const SceneContext& context, const Camera& camera,
                                          const RenderParams& params, const Image& reference, std::string& report,
                                          std::vector<ExtraLayer>& layers) {
  AdaptiveLensParams ap;
  ap.bounces = params.bounces;
  ap.seed = params.seed;
  ap.threads = params.threads;
  ap.pilot_spp = o.pilot_spp;
  ap.max_spp = o.max_spp;
  ap.target_error = o.analysis.target_error;
  ap.time_budget = o.time_budget;
  ap.ray_budget = o.ray_budget;
  ap.stop_at_target = stops_at_target(o);
  AdaptiveLensRender render(context, camera, ap);
  // The pilot is the first checkpoint.
  if (!o.report_path.empty()) report += report_line(o.method, render.result(), reference);
  run_passes(render, o, reference, report);
  layers.push_back({"samples.Y", render.samples_per_pixel()});
  layers.push_back({"variance.Y", render.relative_variance()});
  if (!o.quiet)
    for (const AdaptiveLensPass& p : render.passes())
      if (p.target_error > 0.0f)
        std::fprintf(stderr, "fdof: pass E %.4g: %.3f s, %llu primary rays (all so far)\n", double(p.target_error), p.seconds,
                     (unsigned long long)p.primary_rays);
      else  // the pilot: a fixed count per pixel, no target error
        std::fprintf(stderr, "fdof: pilot pass, %d spp: %.3f s, %llu primary rays\n", ap.pilot_spp, p.seconds,
                     (unsigned long long)p.primary_rays);
  return render.result();
}

// Blur: pinhole samples (doubling passes when a report is asked for), each pass blurred.
RenderResult render_blur_command(const RenderOptions& o, const SceneContext& context, const Camera& camera,
                                 const RenderParams& params, const Image& reference, std::string& report,
                                 std::vector<ExtraLayer>& layers) {
  ProgressBar bar(o.quiet);
  BlurRender render(context, camera, params, BlurParams{o.max_blur_radius});
  int done = 0;
  while (done < params.spp) {
    const int pass = o.report_path.empty() ? params.spp : std::min(std::max(done, 1), params.spp - done);
    render.add_samples(pass, nullptr, [&](float f) { bar.update((float(done) + f * float(pass)) / float(params.spp)); });
    done = render.samples_done();
    if (!o.report_path.empty()) report += report_line(o.method, render.result(), reference);
  }
  bar.finish();
  layers.push_back({"coc.Y", render.coc()});
  return render.result();
}

}  // namespace

int run_render(const std::vector<std::string>& args) {
  const ParsedArgs parsed = parse_flags("render", args, render_flags());
  if (parsed.has("--help")) {
    std::printf("%s", command_help("render", "SCENE [flags] -o OUT.exr", render_flags()).c_str());
    return 0;
  }
  const RenderOptions o = parse_render_options(parsed);
  check_output_path("--outfile", o.output, ".exr");
  if (o.png) check_output_folder("--png", png_path_for(o.output));
  if (!o.stats_path.empty()) check_output_path("--stats", o.stats_path, ".json");
  if (!o.report_path.empty()) check_output_path("--report", o.report_path, ".csv");

  const Scene scene = load_scene(o.scene);
  const auto context = make_scene_context(scene);
  const ResolvedCamera cam = resolve_camera(scene, *context, o.camera);
  RenderParams params = o.params;
  params.width = cam.camera.width;
  params.height = cam.camera.height;

  Image reference;
  if (!o.reference_path.empty()) reference = read_reference_rgb("--reference", o.reference_path, params.width, params.height);

  std::string report = std::string(kErrorCsvHeader) + "\n";
  std::vector<ExtraLayer> layers;
  const RenderResult result =
      o.method == "fourier"         ? render_fourier_command(o, *context, cam.camera, params, reference, report, layers)
      : o.method == "adaptive-lens" ? render_adaptive_lens_command(o, *context, cam.camera, params, reference, report, layers)
      : o.method == "blur"          ? render_blur_command(o, *context, cam.camera, params, reference, report, layers)
                                    : render_stratified_command(o, *context, cam.camera, params, reference, report);

  // A budget the render went past says so: the first pass (and fourier's analysis) always run,
  // and a pass that fit by the prediction may take longer than predicted.
  if (o.ray_budget > 0 && result.stats.rays.camera > o.ray_budget)
    warn("--ray-budget " + std::to_string(o.ray_budget) + ": the render took " + std::to_string(result.stats.rays.camera) +
         " primary rays; its first pass always runs, whatever the budget");
  if (o.time_budget > 0.0 && result.stats.total_seconds > o.time_budget) {
    char text[160];
    std::snprintf(text, sizeof text, "--time-budget %g: the render took %.3f s; its first pass always runs, and a pass is "
                  "started on a prediction of its time", o.time_budget, result.stats.total_seconds);
    warn(text);
  }
  RenderMetadata meta = make_render_metadata(o.scene, o.method, cam, params);
  if (o.method == "fourier" || o.method == "adaptive-lens") meta.target_error = o.analysis.target_error;
  add_method_settings(meta, o.method, o.analysis, o.pilot_spp, o.max_spp, o.max_blur_radius, o.time_budget, o.ray_budget,
                      o.refinement, o.neyman);
  OutputFiles outputs;
  outputs.write(o.output, [&](const std::string& to) { write_exr(to, make_render_exr(result, meta, layers)); });
  if (o.png) outputs.write(png_path_for(o.output), [&](const std::string& to) { write_png_tonemapped(to, beauty_rgb(result.beauty)); });
  if (!o.stats_path.empty()) outputs.write(o.stats_path, [&](const std::string& to) { write_text_file(to, render_stats_json(result.stats)); });
  if (!o.report_path.empty()) outputs.write(o.report_path, [&](const std::string& to) { write_text_file(to, report); });
  const std::vector<std::string> written = outputs.paths();
  outputs.commit();

  if (!o.quiet) {
    std::fprintf(stderr, "fdof: %s %dx%d, %llu image samples, focus %.4g m, %s: %.2f s, %llu primary rays\n",
                 o.method.c_str(), params.width, params.height, (unsigned long long)result.stats.image_samples,
                 double(cam.lens.focus_distance), describe_aperture(cam.lens.aperture_diameter, cam.fstop, cam.lens.blades, cam.lens.blade_rotation).c_str(),
                 result.stats.total_seconds, (unsigned long long)result.stats.rays.camera);
    std::string list;
    for (const std::string& p : written) list += (list.empty() ? "" : ", ") + p;
    std::fprintf(stderr, "fdof: wrote %s\n", list.c_str());
  }
  if (!reference.pixels.empty()) {
    const ImageErrors e = measure_errors(beauty_rgb(result.beauty), reference);
    std::printf("error against %s: relMSE %.6g, RMSE %.6g, PSNR %.2f dB, SSIM %.4f, time %.3f s, %llu primary rays\n",
                o.reference_path.c_str(), e.relmse, e.rmse, e.psnr, e.ssim, result.stats.total_seconds,
                (unsigned long long)result.stats.rays.camera);
  }
  return 0;
}

std::string analysis_stats_json(const AnalysisMaps& maps, const FourierEstimate& planned) {
  nlohmann::ordered_json j;
  nlohmann::ordered_json seconds;
  seconds["total"] = maps.total_seconds;
  seconds["analysis"] = maps.total_seconds;
  for (const StageTime& s : maps.stages) seconds[s.name] = s.seconds;
  j["seconds"] = seconds;
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const StageTime& s : maps.stages) stages.push_back(s.name);
  j["stages"] = stages;
  j["width"] = maps.width;
  j["height"] = maps.height;
  j["image_samples"] = std::round(planned.image_samples);  // what a fourier render at E places
  j["primary_rays"] = std::round(planned.primary_rays);
  j["density_image_samples"] = maps.image_samples;  // the map's rho (Eq. 5) summed
  j["density_primary_rays"] = maps.primary_rays;
  j["analysis_rays"] = maps.analysis_rays;
  j["depth_rays"] = maps.depth_rays;
  j["depth_map"] = maps.depth_drawn ? "rasterized" : "traced";
  return j.dump(2) + "\n";
}

int run_analyze(const std::vector<std::string>& args) {
  const ParsedArgs parsed = parse_flags("analyze", args, analyze_flags());
  if (parsed.has("--help")) {
    std::printf("%s", command_help("analyze", "SCENE [flags] -o MAPS.exr", analyze_flags()).c_str());
    return 0;
  }
  const AnalyzeOptions o = parse_analyze_options(parsed);
  check_output_path("--outfile", o.output, ".exr");
  if (o.png)
    for (const std::string& path : analysis_png_paths(o.output)) check_output_folder("--png", path);
  if (!o.stats_path.empty()) check_output_path("--stats", o.stats_path, ".json");
  const Scene scene = load_scene(o.scene);
  const auto context = make_scene_context(scene);
  const ResolvedCamera cam = resolve_camera(scene, *context, o.camera);
  const AnalysisMaps maps = analyze(*context, cam.camera, o.params);
  FourierParams fourier;
  fourier.analysis = o.params;
  const FourierEstimate planned = estimate_fourier_render(maps, fourier, cam.camera.aperture_radius > 0.0f);

  ExrFile file;
  file.width = maps.width;
  file.height = maps.height;
  for (const auto& [name, image] : analysis_layers(maps)) file.add_image(*image, {name});
  file.attributes["method"] = std::string("analysis");
  file.attributes["scene"] = o.scene;
  file.attributes["focusDistance"] = cam.lens.focus_distance;
  file.attributes["apertureDiameter"] = cam.lens.aperture_diameter;
  if (has_f_number(cam.lens.aperture_diameter, cam.fstop)) file.attributes["fstop"] = cam.fstop;
  file.attributes["grid"] = o.params.grid;
  file.attributes["targetError"] = o.params.target_error;
  file.attributes["maxImageSpp"] = o.params.max_image_spp;
  file.attributes["maxLensSpp"] = o.params.max_lens_spp;
  file.attributes["imageSamples"] = std::round(planned.image_samples);
  file.attributes["primaryRays"] = std::round(planned.primary_rays);
  file.attributes["densityImageSamples"] = maps.image_samples;
  file.attributes["analysisSeconds"] = maps.total_seconds;
  OutputFiles outputs;
  outputs.write(o.output, [&](const std::string& to) { write_exr(to, file); });
  if (o.png) write_analysis_pngs(o.output, maps, outputs);
  if (!o.stats_path.empty()) outputs.write(o.stats_path, [&](const std::string& to) { write_text_file(to, analysis_stats_json(maps, planned)); });
  outputs.commit();
  if (!o.quiet) {
    std::printf("analysis of %s at %dx%d, focus %.4g m, %s, grid %d:\n", o.scene.c_str(), maps.width, maps.height,
                double(cam.lens.focus_distance), describe_aperture(cam.lens.aperture_diameter, cam.fstop, cam.lens.blades, cam.lens.blade_rotation).c_str(), o.params.grid);
    const double pixels = double(maps.width) * double(maps.height);
    std::printf("  image samples a fourier render at E %.3g places: %.0f (%.3f per pixel): the density map (rho, Eq. 5), "
                "which sums to %.0f, times 0.05 / E, raised where the reconstruction's K neighbours would reach too far\n",
                double(o.params.target_error), planned.image_samples, planned.image_samples / pixels, maps.image_samples);
    std::printf("  primary rays the analysis alone asks for: %.0f (%.2f per pixel, the analysis's %llu camera rays "
                "included). The render asks for more as it goes: lens samples where the light-sampling noise it measures "
                "needs them (most of its rays: in all 1.7 to 8 times this figure on the shipped scenes at E 0.05), and from "
                "E 0.1 on image samples where its samples show jumps this analysis did not predict (--no-refinement: "
                "none); `fdof render --stats` gives what it used\n",
                planned.primary_rays, planned.primary_rays / pixels, (unsigned long long)maps.depth_rays);
    std::printf("  stages:");
    for (const StageTime& s : maps.stages) std::printf(" %s %.2f ms,", s.name.c_str(), s.seconds * 1e3);
    std::printf(" total %.2f ms\n", maps.total_seconds * 1e3);
    std::printf("  depth map: %s; rays the analysis traced: %llu (%s %llu camera rays%s and %llu shadow rays)\n",
                maps.depth_drawn ? "rasterized" : "traced", (unsigned long long)maps.analysis_rays,
                maps.depth_drawn ? "its cells'" : "the depth map's", (unsigned long long)maps.depth_rays,
                maps.depth_drawn ? "" : ", one a pixel,", (unsigned long long)(maps.analysis_rays - maps.depth_rays));
    const std::string pngs = o.png ? " and a PNG per layer beside it (" + analysis_png_paths(o.output)[1] + ", ...)" : "";
    const std::string stats = o.stats_path.empty() ? "" : ", " + o.stats_path;
    std::printf("  wrote %s%s%s\n", o.output.c_str(), pngs.c_str(), stats.c_str());
  }
  return 0;
}

int run_info(const std::vector<std::string>& args) {
  const ParsedArgs parsed = parse_flags("info", args, info_flags());
  if (parsed.has("--help")) {
    std::printf("%s", command_help("info", "SCENE [camera flags]", info_flags()).c_str());
    return 0;
  }
  if (parsed.positional.size() != 1) throw InputError("fdof info", "", "needs exactly one SCENE file");
  const std::string path = parsed.positional[0];
  const CameraSettings settings = parse_camera_settings(parsed);
  const Scene scene = load_scene(path);
  size_t triangles = 0, vertices = 0;
  for (const Mesh& m : scene.meshes) {
    triangles += m.triangles.size();
    vertices += m.positions.size();
  }
  size_t emissive = 0;
  for (const Material& m : scene.materials) emissive += material_is_emissive(scene, m) ? 1 : 0;
  const Bounds b = scene_bounds(scene);
  // The camera as fdof render resolves it (the same size, so that --focus-at picks the same
  // pixel), before anything is printed: a bad flag leaves no half report.
  std::unique_ptr<SceneContext> context;
  ResolvedCamera cam;
  if (!b.empty()) {
    context = make_scene_context(scene);
    cam = resolve_camera(scene, *context, settings);
  }
  std::printf("scene      %s\n", path.c_str());
  std::printf("meshes     %zu\ntriangles  %zu\nvertices   %zu\n", scene.meshes.size(), triangles, vertices);
  std::printf("materials  %zu (%zu emissive)\ntextures   %zu\n", scene.materials.size(), emissive, scene.textures.size());
  std::printf("lights     %zu punctual", scene.lights.size());
  for (const PunctualLight& l : scene.lights)
    std::printf("; %s '%s'", l.type == LightType::point ? "point" : l.type == LightType::spot ? "spot" : "directional",
                l.name.c_str());
  std::printf("\nenvironment %s(%g, %g, %g)\n", scene.default_environment ? "default " : "", double(scene.environment.x),
              double(scene.environment.y), double(scene.environment.z));
  std::printf("cameras    %zu", scene.cameras.size());
  for (const SceneCamera& c : scene.cameras) std::printf("; '%s' yfov %.2f deg", c.name.c_str(), double(glm::degrees(c.yfov)));
  std::printf("\n");
  if (b.empty()) {
    std::printf("bounds     empty\n");
    return 0;
  }
  std::printf("bounds     (%g, %g, %g) to (%g, %g, %g) m\n", double(b.min.x), double(b.min.y), double(b.min.z),
              double(b.max.x), double(b.max.y), double(b.max.z));
  // The depth range from a smaller image of the same view, at the focus found above.
  CameraSettings small = settings;
  small.width = std::min(cam.camera.width, 320);
  small.height = std::max(1, int(std::lround(double(cam.camera.height) * double(small.width) / double(cam.camera.width))));
  small.focus = cam.lens.focus_distance;
  small.focus_at.reset();
  const Image depth = render_depth_map(*context, resolve_camera(scene, *context, small).camera);
  float zmin = kMissDepth, zmax = 0.0f;
  size_t hits = 0;
  for (float z : depth.pixels)
    if (z < kMissDepth) {
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
      ++hits;
    }
  std::string focused_how;
  if (settings.focus_at)
    focused_how = " (on the surface at pixel " + std::to_string(int(settings.focus_at->x)) + "," +
                  std::to_string(int(settings.focus_at->y)) + " of " + std::to_string(cam.camera.width) + "x" +
                  std::to_string(cam.camera.height) + ")";
  else if (cam.autofocused)
    focused_how = " (autofocus on the image centre)";
  std::printf("camera     '%s', focus %.4g m%s, %s\n", cam.scene_camera.name.c_str(), double(cam.lens.focus_distance),
              focused_how.c_str(), describe_aperture(cam.lens.aperture_diameter, cam.fstop, cam.lens.blades, cam.lens.blade_rotation).c_str());
  if (hits) {
    std::printf("depth      %.4g to %.4g m seen from the camera (%.1f%% of pixels hit geometry)\n", double(zmin),
                double(zmax), 100.0 * double(hits) / double(depth.pixel_count()));
  } else {
    std::printf("depth      the camera sees no geometry\n");
  }
  return 0;
}

int run_command_line(const std::vector<std::string>& argv) {
  try {
    if (argv.size() >= 3 && argv[1] == "help") return run_command_line({argv[0], argv[2], "--help"});  // fdof help render
    if (argv.size() < 2) {  // a mistake: the usage to stderr
      std::fprintf(stderr, "%s", usage().c_str());
      return 2;
    }
    if (argv[1] == "--version") {
      std::printf("%s", version_text().c_str());
      return 0;
    }
    if (argv[1] == "--help" || argv[1] == "-h" || argv[1] == "help") {
      std::printf("%s", usage().c_str());
      return 0;
    }
    const std::string command = argv[1];
    const std::vector<std::string> args(argv.begin() + 2, argv.end());
    if (command == "render") return run_render(args);
    if (command == "info") return run_info(args);
    if (command == "analyze") return run_analyze(args);
    if (command == "validate") return run_validate(args);
    if (command == "compare") return run_compare(args);
    const std::string meant = closest_name(command, {"render", "info", "analyze", "validate", "compare"});
    throw InputError(command, "", "unknown command (" + (meant.empty() ? "" : "did you mean " + meant + "? ") + "see fdof --help)");
  } catch (const InputError& e) {
    std::fprintf(stderr, "fdof: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fdof: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace fdof::cli
