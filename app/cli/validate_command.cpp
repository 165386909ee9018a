#include "app/cli/validate_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>

#include "app/cli/cli_util.h"
#include "core/analysis.h"
#include "core/error.h"
#include "core/exr_io.h"
#include "core/false_color.h"
#include "core/render_output.h"
#include "core/validation.h"

namespace fdof::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Windows measured at most before --fft-stride defaults to more than 1. A window takes about
// 50 us on one core, so 640x480 (576 x 416 interior pixels) at stride 1 takes about 12 s on one
// core; larger images get the smallest stride that keeps them below that.
constexpr size_t kDefaultMaxWindows = 262144;

struct ValidateOptions {
  std::string scene;
  std::string output_dir;
  CameraSettings camera;
  AnalysisParams params;
  std::string reference_path, reference2_path;
  int reference_spp = 512;  // each of the two references
  int lens_samples = 256;
  int lens_streams = 4;
  int fft_stride = 0;  // 0 = automatic
  int bounces = 0;
  bool quiet = false;
};

ValidateOptions parse_validate_options(const ParsedArgs& a) {
  ValidateOptions o;
  if (a.positional.size() != 1)
    throw InputError("fdof validate", "",
                     a.positional.empty() ? "needs a SCENE file" : "takes one SCENE file, got " + std::to_string(a.positional.size()));
  o.scene = a.positional[0];
  if (const std::string* v = a.value("--outfile")) o.output_dir = *v;
  if (o.output_dir.empty()) throw InputError("--outfile", "", "an output directory is required (-o DIR)");
  o.camera = parse_camera_settings(a);
  o.params = parse_analysis_params(a);
  if (const std::string* v = a.value("--reference")) o.reference_path = *v;
  if (const std::string* v = a.value("--reference2")) o.reference2_path = *v;
  if (o.reference_path.empty() != o.reference2_path.empty())
    throw InputError(o.reference_path.empty() ? "--reference2" : "--reference", "",
                     "the bandwidth is measured on the cross spectrum of two independent references: give both "
                     "--reference A.exr and --reference2 B.exr (renders with different seeds), or neither");
  if (!o.reference_path.empty() && o.reference_path == o.reference2_path)
    throw InputError("--reference2", o.reference2_path, "is the same file as --reference: the two references must have independent noise");
  if (auto n = get_int(a, "--reference-spp", 1, 1 << 20)) o.reference_spp = *n;
  if (!o.reference_path.empty() && a.has("--reference-spp"))
    warn("--reference-spp is ignored: the references are read from " + o.reference_path + " and " + o.reference2_path);
  if (auto n = get_int(a, "--lens-samples", 256, 1 << 20)) o.lens_samples = *n;
  if (auto n = get_int(a, "--lens-streams", 1, 64)) o.lens_streams = *n;
  if (o.lens_samples / o.lens_streams < 2)
    throw InputError("--lens-streams", std::to_string(o.lens_streams), "leaves fewer than 2 lens samples per stream");
  if (auto n = get_int(a, "--fft-stride", 1, 4096)) o.fft_stride = *n;
  if (auto n = get_int(a, "--bounces", 0, 64)) o.bounces = *n;
  o.quiet = a.has("--quiet");
  return o;
}


void check_map(const Image& map, int width, int height, const char* name) {
  if (map.width != width || map.height != height || map.channels < 1 ||
      map.pixels.size() != size_t(width) * size_t(height) * size_t(map.channels))
    throw std::runtime_error(std::string("analyze returned a ") + name + " map of " + std::to_string(map.width) + "x" +
                             std::to_string(map.height) + ", expected " + std::to_string(width) + "x" +
                             std::to_string(height));
}

Image first_channel(const Image& img) {
  Image out(img.width, img.height, 1);
  for (size_t p = 0; p < img.pixel_count(); ++p) out.pixels[p] = img.pixels[p * size_t(img.channels)];
  return out;
}

// ---- pictures (core/false_color.h: viridis, legend in real units, one scale per pair) -------

// Measured bandwidth is known at the strided interior pixels: each stands for the stride x stride
// block it starts; the border band stays -1 (no data).
Image fill_strided(const BandwidthMap& measured) {
  Image out = measured.bandwidth;
  const int s = measured.stride, half = kBandwidthWindow / 2;
  if (s == 1) return out;
  for (int y = half; y < out.height; ++y)
    for (int x = half; x < out.width; ++x) {
      if (!bandwidth_interior(out, x, y)) continue;
      const int mx = half + (x - half) / s * s, my = half + (y - half) / s * s;
      out.at(x, y, 0) = measured.bandwidth.at(mx, my, 0);
    }
  return out;
}

Image occluded_or_not(const Image& counts) {
  Image out(counts.width, counts.height, 1);
  for (size_t p = 0; p < counts.pixel_count(); ++p) out.pixels[p] = counts.pixels[p * size_t(counts.channels)] > 0.0f ? 1.0f : 0.0f;
  return out;
}

void write_pictures(OutputFiles& outputs, const std::string& dir, const BandwidthMap& measured_bandwidth, const Image& predicted_bandwidth,
                    const Image& measured_variance, const Image& predicted_variance, const Image& truth_map,
                    const Image& predicted_occlusion, bool pinhole) {
  const fs::path d(dir);
  const Image filled = fill_strided(measured_bandwidth);
  // -1 marks the pixels too close to a border for a window: no data, outside the scale.
  FalseColorScale bw = auto_scale({&filled, &predicted_bandwidth}, false, "cycles/px",
                                  "image bandwidth, 98th percentile", -0.5f);
  bw.lo = std::min(bw.lo, 0.0f);
  outputs.write((d / "bandwidth.png").string(),
                [&](const std::string& to) { write_side_by_side_png(to, filled, predicted_bandwidth, bw); });
  const FalseColorScale lv = auto_scale({&measured_variance, &predicted_variance}, true, "var / (L^2 + 0.01)",
                                        "lens variance, relative");
  outputs.write((d / "lens_variance.png").string(),
                [&](const std::string& to) { write_side_by_side_png(to, measured_variance, predicted_variance, lv); });
  FalseColorScale oc;
  oc.lo = 0.0f;
  oc.hi = 1.0f;
  oc.unit = "1 = yes";
  oc.title = "partially occluded";
  Image truth = truth_map;
  if (pinhole) std::fill(truth.pixels.begin(), truth.pixels.end(), kFalseColorNoData);  // nothing to measure
  outputs.write((d / "occlusion.png").string(), [&](const std::string& to) {
    write_side_by_side_png(to, truth, occluded_or_not(predicted_occlusion), oc,
                           pinhole ? "measured (pinhole: none)" : "measured (brute force)", "predicted (occluders > 0)");
  });
}

nlohmann::ordered_json rays_json(const RayCounts& r) {
  nlohmann::ordered_json j;
  j["camera"] = r.camera;
  j["shadow"] = r.shadow;
  j["bounce"] = r.bounce;
  return j;
}

}  // namespace

const std::vector<FlagSpec>& validate_flags() {
  static const std::vector<FlagSpec> flags = [] {
    std::vector<FlagSpec> all = camera_flags();
    for (const FlagSpec& f : analysis_flags()) all.push_back(f);
    const std::vector<FlagSpec> own = {
        {"--reference", "A.exr", "first reference image (R, G, B at the validation size); needs --reference2; default: two stratified renders, seeds S+1 and S+2"},
        {"--reference2", "B.exr", "second reference, rendered with another seed than --reference (independent noise): the bandwidth is measured on their cross spectrum"},
        {"--reference-spp", "N", "samples per pixel of each of the two rendered references (default 512)"},
        {"--lens-samples", "N", "stratified lens samples per pixel centre for the lens variance and occlusion truth, >= 256 (default 256)"},
        {"--lens-streams", "K", "with --bounces > 0: independent path random streams the lens samples are split over; within a stream every lens sample replays the same path random numbers (default 4). Direct light (--bounces 0) needs none: every light is sampled at every lens point"},
        {"--fft-stride", "S", "measure the 64x64 FFT bandwidth every S pixels (default: 1, or the smallest S that keeps it to 262144 windows: 1 up to 640x480)"},
        {"--bounces", "N", "indirect bounces of the reference and lens paths (default 0: direct light, as the paper's figures; match a --reference's)"},
        {"--seed", "S", "seed of the reference, the analysis and the lens samples (default 0)"},
        {"--threads", "T", "worker threads, 0 = all cores (default 0)"},
        {"--quiet", nullptr, "no progress and no summary"},
        {"--outfile", "DIR", "output directory (also -o), created if needed; required"},
        {"--help", nullptr, "print this help"},
    };
    all.insert(all.end(), own.begin(), own.end());
    return all;
  }();
  return flags;
}

int run_validate(const std::vector<std::string>& args) {
  const ParsedArgs parsed = parse_flags("validate", args, validate_flags());
  if (parsed.has("--help")) {
    std::printf("%s", command_help("validate", "SCENE [flags] -o DIR", validate_flags()).c_str());
    return 0;
  }
  const auto t_start = Clock::now();
  const ValidateOptions o = parse_validate_options(parsed);
  auto say = [&](const std::string& line) {
    if (!o.quiet) std::fprintf(stderr, "fdof validate: %s\n", line.c_str());
  };

  const Scene scene = load_scene(o.scene);
  const auto context = make_scene_context(scene);
  const ResolvedCamera cam = resolve_camera(scene, *context, o.camera);
  const Camera& camera = cam.camera;
  const int w = camera.width, h = camera.height;

  // Check the cheap inputs before any expensive work.
  Image reference_rgb[2];
  if (!o.reference_path.empty()) {
    reference_rgb[0] = read_reference_rgb("--reference", o.reference_path, w, h);
    reference_rgb[1] = read_reference_rgb("--reference2", o.reference2_path, w, h);
  }
  const OutputFolder folder("--outfile", o.output_dir);
  const fs::path dir(o.output_dir);
  const auto out = [&](const std::string& name) { return (dir / name).string(); };
  // Every file at the end, all or none: a failure after the references leaves none of them.
  check_output_names("--outfile", o.output_dir,
                    {"reference.exr", "reference2.exr", "reference.png", "bandwidth.png", "lens_variance.png", "occlusion.png",
                     "maps.exr", "validation.json"});
  OutputFiles outputs;

  nlohmann::ordered_json seconds;
  nlohmann::ordered_json samples;

  // 1. Two references with independent noise (seeds S+1 and S+2).
  auto t0 = Clock::now();
  if (reference_rgb[0].pixels.empty()) {
    say("two references " + std::to_string(w) + "x" + std::to_string(h) + ", " + std::to_string(o.reference_spp) +
        " spp each");
    RayCounts reference_rays;
    for (int k = 0; k < 2; ++k) {
      RenderParams rp;
      rp.width = w;
      rp.height = h;
      rp.spp = o.reference_spp;
      rp.bounces = o.bounces;
      rp.seed = o.params.seed + 1 + uint64_t(k);
      rp.threads = o.params.threads;
      ProgressBar bar(o.quiet, k == 0 ? "reference" : "reference2");
      const RenderResult r = render_stratified(*context, camera, rp, [&](float f) { bar.update(f); });
      bar.finish();
      reference_rgb[k] = beauty_rgb(r.beauty);
      const RenderMetadata meta = make_render_metadata(o.scene, "stratified", cam, rp);
      const std::string name = k == 0 ? "reference.exr" : "reference2.exr";
      outputs.write(out(name), [&](const std::string& to) { write_exr(to, make_render_exr(r, meta)); });
      reference_rays += r.stats.rays;
    }
    samples["reference_spp"] = o.reference_spp;
    samples["references"] = 2;
    samples["reference_rays"] = rays_json(reference_rays);
  } else {
    samples["reference_spp"] = nullptr;
    samples["references"] = 2;
  }
  seconds["reference"] = seconds_since(t0);
  const Image reference_lum1 = luminance_image(reference_rgb[0]);
  const Image reference_lum2 = luminance_image(reference_rgb[1]);
  // The normalisation's L: the mean of the two references, the best estimate at hand.
  Image reference_lum = reference_lum1;
  for (size_t p = 0; p < reference_lum.pixel_count(); ++p)
    reference_lum.pixels[p] = 0.5f * (reference_lum1.pixels[p] + reference_lum2.pixels[p]);
  Image reference_mean_rgb = reference_rgb[0];
  for (size_t i = 0; i < reference_mean_rgb.pixels.size(); ++i)
    reference_mean_rgb.pixels[i] = 0.5f * (reference_rgb[0].pixels[i] + reference_rgb[1].pixels[i]);

  // 2. Predictions.
  say("analysis, grid " + std::to_string(o.params.grid));
  t0 = Clock::now();
  const AnalysisMaps maps = analyze(*context, camera, o.params);
  seconds["analysis"] = seconds_since(t0);
  check_map(maps.bandwidth, w, h, "bandwidth");
  check_map(maps.lens_variance, w, h, "lens_variance");
  check_map(maps.occlusion, w, h, "occlusion");
  const Image predicted_bandwidth = first_channel(maps.bandwidth);
  const Image predicted_variance = first_channel(maps.lens_variance);
  const Image predicted_occlusion = first_channel(maps.occlusion);

  // 3. Image bandwidth.
  const int stride = o.fft_stride > 0 ? o.fft_stride : auto_bandwidth_stride(w, h, kDefaultMaxWindows);
  say("64x64 windowed cross spectra every " + std::to_string(stride) + " pixels");
  t0 = Clock::now();
  const BandwidthMap measured_bandwidth = measure_cross_bandwidth_map(reference_lum1, reference_lum2, stride, o.params.threads);
  seconds["bandwidth_measurement"] = seconds_since(t0);
  const BandwidthComparison bw =
      compare_bandwidth(measured_bandwidth.bandwidth, window_max(predicted_bandwidth, kBandwidthWindowRadius));
  const BandwidthComparison bw_pointwise = compare_bandwidth(measured_bandwidth.bandwidth, predicted_bandwidth);
  if (bw.pixels == 0)
    warn("the image has no interior pixel (at least 32 pixels from every border): no bandwidth measured");

  // 4 and 5. Lens variance and the occlusion truth, from the same lens rays.
  // Direct light is measured with every light at every lens point; paths with bounces need
  // common random numbers.
  const bool direct = o.bounces == 0;
  say(std::to_string(o.lens_samples) + " lens samples per pixel" +
      (direct ? std::string(", direct light from every light at each lens point (") + std::to_string(kDirectLightSamples) +
                    " stratified samples of the emitters, common to the pixel)"
              : std::string(" in ") + std::to_string(o.lens_streams) + " common-random-number streams"));
  t0 = Clock::now();
  LensMaps lens;
  {
    ProgressBar bar(o.quiet, "lens");
    LensMeasureParams lp;
    lp.samples = o.lens_samples;
    lp.streams = direct ? 1 : o.lens_streams;
    lp.random = direct ? LensRandom::direct : LensRandom::common;
    lp.seed = o.params.seed;
    lp.threads = o.params.threads;
    lens = measure_lens_maps(*context, camera, TraceSettings{o.bounces}, reference_lum, lp, [&](float f) { bar.update(f); });
  }
  seconds["lens_measurement"] = seconds_since(t0);
  const LensVarianceComparison lv = compare_lens_variance(lens.variance, predicted_variance);
  const bool pinhole = !(camera.aperture_radius > 0.0f);
  const OcclusionComparison oc = compare_occlusion(lens.occluded, predicted_occlusion);

  // 6. Pictures, maps and the summary.
  t0 = Clock::now();
  outputs.write(out("reference.png"), [&](const std::string& to) { write_png_tonemapped(to, reference_mean_rgb); });
  write_pictures(outputs, o.output_dir, measured_bandwidth, predicted_bandwidth, lens.variance, predicted_variance, lens.occluded,
                 predicted_occlusion, pinhole);
  ExrFile exr;
  exr.width = w;
  exr.height = h;
  exr.add_image(measured_bandwidth.bandwidth, {"bandwidth_measured.Y"});
  exr.add_image(predicted_bandwidth, {"bandwidth_predicted.Y"});
  exr.add_image(lens.variance, {"lens_variance_measured.Y"});
  exr.add_image(predicted_variance, {"lens_variance_predicted.Y"});
  exr.add_image(lens.occluded, {"occlusion_measured.Y"});
  exr.add_image(predicted_occlusion, {"occlusion_predicted.Y"});
  exr.add_image(reference_lum1, {"reference_luminance.Y"});
  exr.add_image(reference_lum2, {"reference2_luminance.Y"});
  exr.attributes["scene"] = o.scene;
  outputs.write(out("maps.exr"), [&](const std::string& to) { write_exr(to, exr); });
  seconds["output"] = seconds_since(t0);
  seconds["total"] = seconds_since(t_start);

  samples["lens_samples_per_pixel"] = lens.samples;
  samples["lens_streams_per_pixel"] = lens.streams;
  samples["lens_light_samples"] = direct ? kDirectLightSamples : 0;
  samples["lens_paths"] = uint64_t(w) * uint64_t(h) * uint64_t(lens.samples);
  samples["lens_rays"] = rays_json(lens.rays);
  samples["occlusion_rays"] = lens.occlusion_rays;
  samples["fft_windows"] = measured_bandwidth.measured;
  samples["analysis_image_samples"] = maps.image_samples;
  samples["analysis_primary_rays"] = maps.primary_rays;
  samples["analysis_rays"] = maps.analysis_rays;

  nlohmann::ordered_json j;
  j["scene"] = o.scene;
  j["width"] = w;
  j["height"] = h;
  j["bandwidth_conservative_fraction"] = bw.conservative_fraction;
  j["bandwidth_median_ratio"] = bw.median_ratio;
  j["bandwidth_conservative_fraction_pointwise"] = bw_pointwise.conservative_fraction;
  j["bandwidth_median_ratio_pointwise"] = bw_pointwise.median_ratio;
  j["lens_variance_spearman"] = lv.spearman;
  j["lens_variance_conservative_fraction"] = lv.conservative_fraction;
  j["occlusion_recall"] = oc.recall;
  j["occlusion_precision"] = oc.precision;
  nlohmann::ordered_json counts;
  counts["bandwidth_pixels"] = bw.pixels;
  counts["bandwidth_pixels_measured_positive"] = bw.positive;
  counts["lens_variance_pixels"] = lv.pixels;
  counts["occlusion_pixels"] = oc.pixels;
  counts["occlusion_true"] = oc.truth;
  counts["occlusion_predicted"] = oc.predicted;
  counts["occlusion_true_positive"] = oc.true_positive;
  j["pixels"] = counts;
  nlohmann::ordered_json notes = nlohmann::ordered_json::array();
  notes.push_back(
      "bandwidth comparison: a windowed FFT cannot place a frequency within its window, so the measurement at a pixel is "
      "compared with the largest prediction within 12 pixels (the standard deviation of the 64-sample Hann window's weight); "
      "the *_pointwise keys compare with the prediction at the pixel itself");
  notes.push_back(
      "bandwidth: radial 98th percentile of the positive cross-power spectrum Re(X1 conj X2) of 64x64 Hann-windowed "
      "FFTs of two independent references (different seeds), non-DC, cycles per pixel, at interior pixels (>= 32 from "
      "every border) every fft_stride pixels. The cross power's expectation is the signal's power while independent "
      "Monte Carlo noise averages out (a single image's power spectrum reads the residual noise as white "
      "high-frequency detail): negative bins, noise only, are clamped to 0, and a window measures 0 when its positive "
      "cross power is below 1e-6 of the mean squared luminance or not above 2 times the sum of |negative bins| (the "
      "noise's symmetric share). Hann leakage puts a pure tone on bin (k, 0) at |(k+1, 1)|/64, about one bin high");
  notes.push_back(
      direct ? "lens variance: sample variance of the direct light's luminance over the lens samples through the pixel "
               "centre, each lens sample lit by every punctual light exactly and by the same stratified samples of the "
               "emitters (see lens_light_samples), so that the variance is that of the radiance over the lens, not the "
               "light sampler's noise; divided by (L^2 + 0.01), L the mean of the two references' luminance"
             : "lens variance: pooled sample variance of the path luminance over the lens samples through the pixel "
               "centre, with common random numbers: the lens samples are split into lens_streams_per_pixel blocks and "
               "every sample of a block replays the same path random stream, so the light-sampling choices are the same "
               "across the lens and the variance is the lens variation, not the path tracer's noise; divided by "
               "(L^2 + 0.01), L the mean of the two references' luminance");
  notes.push_back("occlusion truth: some lens ray's first hit is more than 10% nearer in view depth than the centre ray's "
                  "(a blocker) or more than 10% farther (the centre's point is in front: seeing past an edge); a miss is "
                  "infinitely far; which mesh is hit is irrelevant, so contact lines do not count");
  if (pinhole)
    notes.push_back("the aperture is 0: no pixel is partially occluded, so occlusion_recall = 1 by convention "
                    "(precision = 1 only if nothing is predicted)");
  if (oc.truth == 0 && !pinhole) notes.push_back("no pixel is partially occluded: occlusion_recall = 1 by convention");
  if (oc.predicted == 0) notes.push_back("no pixel is predicted occluded: occlusion_precision = 1 by convention");
  j["notes"] = notes;

  nlohmann::ordered_json cj;
  cj["name"] = cam.scene_camera.name;
  cj["focus_distance"] = cam.lens.focus_distance;
  cj["autofocused"] = cam.autofocused;
  cj["aperture_diameter"] = cam.lens.aperture_diameter;
  cj["fstop"] = has_f_number(cam.lens.aperture_diameter, cam.fstop) ? nlohmann::ordered_json(cam.fstop) : nlohmann::ordered_json();
  cj["blades"] = cam.lens.blades;
  cj["blade_rotation"] = cam.lens.blade_rotation;
  cj["yfov"] = camera.yfov;
  j["camera"] = cj;

  nlohmann::ordered_json pj;
  pj["grid"] = o.params.grid;
  pj["max_image_spp"] = o.params.max_image_spp;
  pj["min_image_spp"] = o.params.min_image_spp;
  pj["max_lens_spp"] = o.params.max_lens_spp;
  pj["target_error"] = o.params.target_error;
  pj["spectrum_samples"] = o.params.spectrum_samples;
  pj["seed"] = o.params.seed;
  pj["threads"] = o.params.threads;
  pj["reference"] = o.reference_path.empty() ? nlohmann::ordered_json("rendered") : nlohmann::ordered_json(o.reference_path);
  pj["reference2"] = o.reference_path.empty() ? nlohmann::ordered_json("rendered") : nlohmann::ordered_json(o.reference2_path);
  pj["reference_seeds"] = o.reference_path.empty()
                              ? nlohmann::ordered_json::array({o.params.seed + 1, o.params.seed + 2})
                              : nlohmann::ordered_json(nullptr);
  pj["reference_spp"] = o.reference_path.empty() ? nlohmann::ordered_json(o.reference_spp) : nlohmann::ordered_json(nullptr);
  pj["lens_samples"] = o.lens_samples;
  // As measured: direct light samples every light at each lens point, one stream; with bounces
  // the lens samples are split into streams of common random numbers.
  pj["lens_streams"] = lens.streams;
  pj["lens_random"] = direct ? "every light at each lens point, the emitters' samples common to the pixel" : "common";
  pj["bounces"] = o.bounces;
  pj["fft_window"] = kBandwidthWindow;
  pj["fft_stride"] = stride;
  pj["bandwidth_percentile"] = kBandwidthPercentile;
  pj["bandwidth_cross_negligible"] = kNegligibleCrossEnergy;
  pj["bandwidth_cross_noise_factor"] = kCrossNoiseFactor;
  pj["occlusion_depth_tolerance"] = 0.1;
  j["parameters"] = pj;
  j["samples"] = samples;
  j["seconds"] = seconds;
  nlohmann::ordered_json stages;
  for (const StageTime& s : maps.stages) stages[s.name] = s.seconds;
  j["analysis_stages"] = stages;
  // The files written, by name in the folder, and this one.
  std::vector<std::string> files;
  for (const std::string& path : outputs.paths()) files.push_back(fs::path(path).filename().string());
  files.push_back("validation.json");
  j["files"] = files;
  outputs.write(out("validation.json"), [&](const std::string& to) { write_text_file(to, j.dump(2) + "\n"); });
  outputs.commit();

  if (!o.quiet) {
    // A figure with nothing to measure it on (an image with no interior pixel) reads n/a, as
    // the JSON's null.
    const auto figure = [](double v, const char* format, double scale = 1.0) { return format_figure(format, v * scale, "n/a"); };
    std::printf("validation of %s, %dx%d, focus %.4g m, %s, written to %s\n", o.scene.c_str(), w, h,
                double(cam.lens.focus_distance), describe_aperture(cam.lens.aperture_diameter, cam.fstop, cam.lens.blades, cam.lens.blade_rotation).c_str(),
                o.output_dir.c_str());
    std::printf("  bandwidth:     prediction >= measurement at %s of %zu interior pixels (stride %d); median "
                "predicted/measured %s over %zu\n",
                figure(bw.conservative_fraction, "%.1f%%", 100.0).c_str(), bw.pixels, stride,
                figure(bw.median_ratio, "%.3g").c_str(), bw.positive);
    std::printf("  lens variance: Spearman %s; prediction >= measurement at %s of %zu pixels (%d lens samples)\n",
                figure(lv.spearman, "%.3f").c_str(), figure(lv.conservative_fraction, "%.1f%%", 100.0).c_str(), lv.pixels,
                lens.samples);
    std::printf("  occlusion:     recall %s, precision %s (%zu truly occluded, %zu predicted, %zu both)%s\n",
                figure(oc.recall, "%.3f").c_str(), figure(oc.precision, "%.3f").c_str(), oc.truth, oc.predicted,
                oc.true_positive, pinhole ? " - pinhole: recall 1 by convention" : "");
    std::printf("  seconds:       reference %.2f, analysis %.2f, FFT %.2f, lens %.2f, total %.2f\n",
                seconds["reference"].get<double>(), seconds["analysis"].get<double>(),
                seconds["bandwidth_measurement"].get<double>(), seconds["lens_measurement"].get<double>(),
                seconds["total"].get<double>());
  }
  return 0;
}

}  // namespace fdof::cli
