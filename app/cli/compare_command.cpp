#include "app/cli/compare_command.h"

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <sstream>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "app/cli/cli_util.h"
#include "app/cli/options.h"
#include "core/adaptive.h"
#include "core/adaptive_lens.h"
#include "core/blur_method.h"
#include "core/error.h"
#include "core/exr_io.h"
#include "core/made_files.h"
#include "core/metrics.h"
#include "core/reference_cache.h"
#include "core/render_output.h"
#include "core/texture.h"

namespace fdof::cli {
namespace fs = std::filesystem;

ImageErrors measure_errors(const Image& rgb, const Image& reference) {
  return {relative_mse(rgb, reference), rmse(rgb, reference), psnr(rgb, reference), ssim(rgb, reference)};
}

std::string error_csv_row(const std::string& method, double seconds, uint64_t primary_rays, const ImageErrors& e) {
  char line[256];
  std::snprintf(line, sizeof line, "%s,%.6f,%llu,%.8g,%.8g,%.4f,%.6f\n", method.c_str(), seconds,
                (unsigned long long)primary_rays, e.relmse, e.rmse, e.psnr, e.ssim);
  return line;
}

double relmse_at_time(const MethodCurve& curve, double seconds) {
  double out = NAN;
  for (const Checkpoint& c : curve.checkpoints)
    if (c.seconds <= seconds) out = c.errors.relmse;
  return out;
}

double time_to_relmse(const MethodCurve& curve, double relmse) {
  for (const Checkpoint& c : curve.checkpoints)
    if (c.errors.relmse <= relmse) return c.seconds;
  return NAN;
}

std::vector<CropRegion> regions_of_disagreement(const Image& reference, const std::vector<const Image*>& images, int size,
                                                int count) {
  const int w = reference.width, h = reference.height;
  size = std::max(1, std::min({size, w, h}));
  // Summed-area tables of each image's per-pixel relMSE.
  std::vector<std::vector<double>> tables;
  for (const Image* img : images) {
    std::vector<double> t(size_t(w + 1) * size_t(h + 1), 0.0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double e = 0.0;
        for (int c = 0; c < 3; ++c) {
          const double a = img->at(x, y, c), b = reference.at(x, y, c);
          e += (a - b) * (a - b) / (b * b + 0.01);
        }
        t[size_t(y + 1) * (w + 1) + x + 1] = e / 3.0 + t[size_t(y) * (w + 1) + x + 1] + t[size_t(y + 1) * (w + 1) + x] -
                                            t[size_t(y) * (w + 1) + x];
      }
    tables.push_back(std::move(t));
  }
  auto window = [&](const std::vector<double>& t, int x, int y) {
    return (t[size_t(y + size) * (w + 1) + x + size] - t[size_t(y) * (w + 1) + x + size] - t[size_t(y + size) * (w + 1) + x] +
            t[size_t(y) * (w + 1) + x]) /
           double(size * size);
  };
  std::vector<CropRegion> candidates;
  const int stride = std::max(1, size / 4);
  for (int y = 0; y + size <= h; y += stride)
    for (int x = 0; x + size <= w; x += stride) {
      double lo = INFINITY, hi = -INFINITY;
      for (const auto& t : tables) {
        const double e = window(t, x, y);
        lo = std::min(lo, e);
        hi = std::max(hi, e);
      }
      candidates.push_back({x, y, size, tables.empty() ? 0.0 : hi - lo});
    }
  std::stable_sort(candidates.begin(), candidates.end(), [](const CropRegion& a, const CropRegion& b) { return a.spread > b.spread; });
  std::vector<CropRegion> out;
  for (const CropRegion& c : candidates) {
    if (int(out.size()) >= count) break;
    bool overlaps = false;
    for (const CropRegion& o : out) overlaps |= std::abs(c.x - o.x) < size && std::abs(c.y - o.y) < size;
    if (!overlaps) out.push_back(c);
  }
  return out;
}

std::string find_plot_script() {
  if (const char* env = std::getenv("FDOF_PLOT_SCRIPT"); env && *env) return fs::exists(env) ? env : "";
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> dirs;
  if (!ec)
    for (fs::path d = exe.parent_path(); !d.empty() && dirs.size() < 4; d = d.parent_path()) {
      dirs.push_back(d);
      if (d == d.root_path()) break;
    }
  dirs.push_back(fs::current_path(ec));
  for (const fs::path& d : dirs)
    if (fs::is_regular_file(d / "scripts" / "plot_errors.sh", ec)) return (d / "scripts" / "plot_errors.sh").string();
  return "";
}

namespace {

class Recorder {
 public:
  Recorder(const std::string& method, const Image& reference, MethodRun& run) : reference_(reference), run_(run) {
    run_.curve.method = method;
  }
  void record(const RenderResult& r) {
    run_.curve.checkpoints.push_back(
        {r.stats.total_seconds, r.stats.rays.camera, measure_errors(beauty_rgb(r.beauty), reference_)});
    run_.final = r;
  }

 private:
  const Image& reference_;
  MethodRun& run_;
};

constexpr int kMaxSpp = 1 << 24;
constexpr double kLastPassTimeShare = 0.9;

// Stratified and blur: sample counts per pass 1, 1, 2, 4, ... (each pass doubles the count
// so far), the last one cut to what the budget still holds, predicted from the seconds per
// sample per pixel so far (plus, for blur, one more blur). As fourier's last pass, it may take
// kLastPassTimeShare of the time left: the prediction is extrapolated from passes of another size,
// and sized to all of it the last pass ran a few milliseconds past the budget.
template <class Render>
void run_doubling(Render& render, double budget, Recorder& rec, bool blur) {
  int pass = 1;
  double blur_seconds = 0.0;
  while (true) {
    render.add_samples(pass);
    const double before = render.stats().stage_seconds("blur");
    const RenderResult r = render.result();
    blur_seconds = r.stats.stage_seconds("blur") - before;
    rec.record(r);
    const int done = render.samples_done();
    const double per_spp = r.stats.stage_seconds("trace") / double(done);
    const double remaining = kLastPassTimeShare * (budget - r.stats.total_seconds) - (blur ? blur_seconds : 0.0);
    const double fit = per_spp > 0.0 ? std::floor(remaining / per_spp) : double(done);
    const int next = int(std::min<double>({double(done), fit, double(kMaxSpp - done)}));
    if (next < 1) break;
    pass = next;
  }
}

}  // namespace

MethodRun run_method_within_budget(const std::string& method, const CompareOptions& o, const SceneContext& context, const Camera& camera,
                     const Image& reference) {
  MethodRun run;
  Recorder rec(method, reference, run);
  RenderParams params;
  params.width = camera.width;
  params.height = camera.height;
  params.bounces = o.bounces;
  params.seed = o.seed;
  params.threads = o.threads;
  if (method == "stratified") {
    StratifiedRender render(context, camera, params);
    run_doubling(render, o.time_budget, rec, false);
  } else if (method == "blur") {
    BlurRender render(context, camera, params, BlurParams{o.max_blur_radius});
    run_doubling(render, o.time_budget, rec, true);
    run.layers.push_back({"coc.Y", render.coc()});
  } else if (method == "adaptive-lens") {
    AdaptiveLensParams ap;
    ap.bounces = o.bounces;
    ap.seed = o.seed;
    ap.threads = o.threads;
    ap.pilot_spp = o.pilot_spp;
    ap.stop_at_target = false;
    ap.time_budget = o.time_budget;
    AdaptiveLensRender render(context, camera, ap);
    rec.record(render.result());
    while (!render.finished()) {
      render.run_pass();
      rec.record(render.result());
    }
    run.layers.push_back({"samples.Y", render.samples_per_pixel()});
  } else if (method == "fourier") {
    FourierParams fp;
    fp.analysis = o.analysis;
    fp.analysis.seed = o.seed;
    fp.analysis.threads = o.threads;
    fp.bounces = o.bounces;
    fp.stop_at_target = false;
    fp.time_budget = o.time_budget;
    // The render's own budget check charges placement per ray, which overestimates the later,
    // larger passes (on the kitchen at 160x120 it stopped at 0.44 s of 3). So the budget is
    // kept here: trace seconds per primary ray, plus the last pass's placement and
    // reconstruction each doubled (they scale with the image samples, which at most double).
    fp.time_budget = 1e30;  // "budgeted", so that passes go on below the target error
    FourierRender render(context, camera, fp);
    double placement_before = 0.0, reconstruction_before = 0.0;
    while (!render.finished()) {
      render.run_pass();
      const double placement = render.stats().stage_seconds("placement") - placement_before;
      const RenderResult r = render.result();
      const double reconstruction = r.stats.stage_seconds("reconstruction") - reconstruction_before;
      placement_before = r.stats.stage_seconds("placement");
      reconstruction_before = r.stats.stage_seconds("reconstruction");
      rec.record(r);
      const PassPlan plan = render.plan_next_pass();
      const double per_ray = r.stats.stage_seconds("trace") /
                             double(std::max<uint64_t>(r.stats.rays.camera - render.maps().depth_rays, 1));  // the passes' rays
      const double predicted = per_ray * double(plan.primary_rays) + 2.0 * (placement + reconstruction);
      if (r.stats.total_seconds + predicted > o.time_budget) break;
    }
    run.layers.push_back({"samples.Y", render.samples_per_pixel()});
    run.layers.push_back({"rays.Y", render.rays_per_pixel()});
  } else {
    throw InputError("--methods", method, "unknown method");
  }
  return run;
}

namespace {

constexpr int kCropCount = 3;  // crops where the methods differ most
// Runs `command` with /bin/sh and returns its wait status (-1 if it could not start). Not
// system(), which ignores SIGINT and SIGQUIT in the caller while the command runs: a Ctrl-C
// then ended the plot script alone (gnuplot exits 1 on it) and compare went on without its
// plots, and a SIGINT sent to fdof alone was lost. Here fdof's own handler stays in place
// (core/made_files.h), and the script gets the signals' default actions at its exec.
int run_shell(const std::string& command) {
  const char* argv[] = {"sh", "-c", command.c_str(), nullptr};
  pid_t pid = 0;
  if (::posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return status;
}

constexpr const char* kPlotNames[] = {"error_vs_time.png", "error_vs_rays.png"};  // scripts/plot_errors.sh's

std::string fmt(const char* format, double v) { return format_figure(format, v, "—"); }

unsigned char display_byte(float linear) {
  const float v = std::clamp(std::isfinite(linear) ? linear : 0.0f, 0.0f, 1.0f);
  return static_cast<unsigned char>(std::lround(linear_to_srgb(v) * 255.0f));
}

// The reference and every method's crop side by side, each scaled up `scale` times, 4 white
// pixels apart.
void write_crop_strip(const std::string& path, const CropRegion& r, const std::vector<const Image*>& tiles, int scale) {
  const int gap = 4, side = r.size * scale, n = int(tiles.size());
  const int width = n * side + (n - 1) * gap, height = side;
  std::vector<unsigned char> bytes(size_t(width) * size_t(height) * 3, 255);
  for (int t = 0; t < n; ++t)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x)
        for (int c = 0; c < 3; ++c)
          bytes[(size_t(y) * width + size_t(t * (side + gap) + x)) * 3 + c] =
              display_byte(tiles[size_t(t)]->at(r.x + x / scale, r.y + y / scale, c));
  write_png_bytes(path, width, height, 3, bytes.data());
}

double window_relmse(const Image& img, const Image& ref, const CropRegion& r) {
  double sum = 0.0;
  for (int y = r.y; y < r.y + r.size; ++y)
    for (int x = r.x; x < r.x + r.size; ++x)
      for (int c = 0; c < 3; ++c) {
        const double a = img.at(x, y, c), b = ref.at(x, y, c);
        sum += (a - b) * (a - b) / (b * b + 0.01);
      }
  return sum / (3.0 * r.size * r.size);
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

int run_compare(const std::vector<std::string>& args) {
  const ParsedArgs parsed = parse_flags("compare", args, compare_flags());
  if (parsed.has("--help")) {
    std::printf("%s", command_help("compare", "SCENE [camera flags] [--methods LIST] [--time-budget S] -o DIR", compare_flags()).c_str());
    return 0;
  }
  const CompareOptions o = parse_compare_options(parsed);
  const Scene scene = load_scene(o.scene);
  const auto context = make_scene_context(scene);
  const ResolvedCamera cam = resolve_camera(scene, *context, o.camera);
  const Camera& camera = cam.camera;
  // The reference given, read before anything is made.
  Reference ref;
  if (!o.reference_path.empty()) ref.rgb = read_reference_rgb("--reference", o.reference_path, camera.width, camera.height);
  const OutputFolder folder("--outfile", o.output_dir);
  const fs::path dir(o.output_dir);
  std::vector<std::string> names = {"reference.png", "errors.csv", "summary.md"};
  names.insert(names.end(), std::begin(kPlotNames), std::end(kPlotNames));
  for (const std::string& method : o.methods)
    for (const char* ext : {".exr", ".png"}) names.push_back(method + ext);
  for (int i = 1; i <= kCropCount; ++i) names.push_back("crop_" + std::to_string(i) + ".png");
  check_output_names("--outfile", o.output_dir, names);
  // Every file at the end, all or none: a failure after the renders leaves none of them.
  OutputFiles outputs;

  // The reference.
  std::string reference_note;
  if (!o.reference_path.empty()) {
    ref.path = o.reference_path;
    reference_note = "given: `" + o.reference_path + "`";
    if (!o.quiet) std::fprintf(stderr, "fdof: reference %s (given)\n", o.reference_path.c_str());
  } else {
    ReferenceSettings rs;
    rs.spp = o.reference_spp;
    rs.bounces = o.bounces;
    rs.seed = o.seed;
    rs.threads = o.threads;
    const std::string cache = o.no_cache ? "" : (o.cache_dir.empty() ? default_reference_cache_dir() : o.cache_dir);
    ProgressBar bar(o.quiet, "reference");
    ref = cached_reference(*context, o.scene, camera, rs, cache, [&](float f) { bar.update(f); });
    bar.finish();
    char note[512];
    std::snprintf(note, sizeof note, "stratified, %d spp, %d bounces, seed stream of %llu; %s", rs.spp, rs.bounces,
                  (unsigned long long)rs.seed,
                  ref.reused ? ("reused from the cache `" + ref.path + "`").c_str()
                             : ref.path.empty() ? "rendered, not cached"
                                                : ("rendered and cached as `" + ref.path + "`").c_str());
    reference_note = note;
    // The first words are what scripts and tests look for.
    if (ref.reused)
      std::printf("reference: reused cached %s\n", ref.path.c_str());
    else
      std::printf("reference: rendered %d spp in %.2f s%s%s\n", rs.spp, ref.render_seconds,
                  ref.path.empty() ? "" : ", cached as ", ref.path.c_str());
  }
  outputs.write((dir / "reference.png").string(), [&](const std::string& to) { write_png_tonemapped(to, ref.rgb); });

  // Every method within the budget.
  std::vector<MethodRun> runs;
  std::string csv = std::string(kErrorCsvHeader) + "\n";
  for (const std::string& method : o.methods) {
    MethodRun run = run_method_within_budget(method, o, *context, camera, ref.rgb);
    for (const Checkpoint& c : run.curve.checkpoints) csv += error_csv_row(method, c.seconds, c.primary_rays, c.errors);
    RenderParams params;
    params.width = camera.width;
    params.height = camera.height;
    params.bounces = o.bounces;
    params.seed = o.seed;
    RenderMetadata meta = make_render_metadata(o.scene, method, cam, params);
    add_method_settings(meta, method, o.analysis, o.pilot_spp, AdaptiveLensParams{}.max_spp, o.max_blur_radius, o.time_budget, 0,
                        JumpRefinementParams{}.enabled, FourierParams{}.neyman_noise_samples);
    outputs.write((dir / (method + ".exr")).string(),
                  [&](const std::string& to) { write_exr(to, make_render_exr(run.final, meta, run.layers)); });
    outputs.write((dir / (method + ".png")).string(),
                  [&](const std::string& to) { write_png_tonemapped(to, beauty_rgb(run.final.beauty)); });
    if (!o.quiet) {
      const Checkpoint& last = run.curve.checkpoints.back();
      std::fprintf(stderr, "fdof: %-13s %2zu checkpoints, %.2f s, %llu primary rays, relMSE %.5g\n", method.c_str(),
                   run.curve.checkpoints.size(), last.seconds, (unsigned long long)last.primary_rays, last.errors.relmse);
    }
    runs.push_back(std::move(run));
  }
  outputs.write((dir / "errors.csv").string(), [&](const std::string& to) { write_text_file(to, csv); });

  // Plots, drawn in a folder of their own beside the outputs (the script reads its errors.csv and
  // writes its PNGs there), then staged with the rest.
  std::string plot_note;
  if (o.plots) {
    const std::string script = find_plot_script();
    if (script.empty()) {
      warn("scripts/plot_errors.sh not found (set FDOF_PLOT_SCRIPT): no plots");
      plot_note = "not drawn: scripts/plot_errors.sh was not found";
    } else {
      // Any failure here is the plots' alone: a warning, and the other files are written.
      const fs::path plots = temporary_path_for((dir / "plots").string());
      // What a signal removes: the folder, once the files the script is known to write are gone.
      std::vector<std::string> plot_files = {plots.string(), (plots / "errors.csv").string()};
      for (const char* name : kPlotNames) plot_files.push_back((plots / name).string());
      for (const std::string& f : plot_files) track_made_file(f);
      std::error_code error;
      bool drawn = false;
      std::string cmd;
      if (fs::create_directory(plots, error) && !error) {
        try {
          write_text_file((plots / "errors.csv").string(), csv);
          cmd = "sh " + shell_quote(script) + " " + shell_quote(plots.string()) + (o.quiet ? " >/dev/null 2>&1" : "");
          drawn = run_shell(cmd) == 0;
          for (const char* name : kPlotNames) drawn = drawn && fs::is_regular_file(plots / name, error);
        } catch (const std::exception& e) {
          warn(std::string("the plots' errors.csv could not be written: ") + e.what());
        }
      }
      if (drawn) {
        for (const char* name : kPlotNames)
          outputs.write((dir / name).string(), [&](const std::string& to) {
            std::error_code moved;
            fs::rename(plots / name, to, moved);
            if (moved) throw InputError(to, "", "cannot move the plot into place: " + moved.message());
          });
      } else {
        const std::string what = cmd.empty() ? "a folder for the plots could not be made" : "`" + cmd + "` drew no plots";
        warn("no plots: " + what);
        plot_note = "not drawn: " + what;
      }
      fs::remove_all(plots, error);
      for (const std::string& f : plot_files) untrack_made_file(f);
    }
  } else {
    plot_note = "not drawn (--no-plots); run `scripts/plot_errors.sh " + dir.string() + "`";
  }

  // Crops where the methods differ most.
  std::vector<Image> finals;
  for (const MethodRun& r : runs) finals.push_back(beauty_rgb(r.final.beauty));
  std::vector<const Image*> images;
  for (const Image& i : finals) images.push_back(&i);
  const int crop_size = std::clamp(std::min(camera.width, camera.height) / 4, std::min({16, camera.width, camera.height}), 64);
  const std::vector<CropRegion> crops = regions_of_disagreement(ref.rgb, images, crop_size, kCropCount);
  const int scale = std::max(1, 128 / crop_size);
  std::vector<const Image*> tiles = {&ref.rgb};
  tiles.insert(tiles.end(), images.begin(), images.end());
  for (size_t i = 0; i < crops.size(); ++i)
    outputs.write((dir / ("crop_" + std::to_string(i + 1) + ".png")).string(),
                  [&](const std::string& to) { write_crop_strip(to, crops[i], tiles, scale); });

  // The summary.
  const double budget = o.time_budget;
  const MethodRun* strat = nullptr;
  for (const MethodRun& r : runs)
    if (r.curve.method == "stratified") strat = &r;
  std::ostringstream md;
  md << "# Error against render time: " << fs::path(o.scene).filename().string() << "\n\n";
  char line[1024];
  std::snprintf(line, sizeof line,
                "Scene `%s`, %dx%d, focus %.4g m, %s, %d bounces, seed %llu, time budget %.3g s per method. Each "
                "method stops after the last of its passes that its prediction says fits the budget; its passes "
                "grow (stratified's and blur's double, adaptive-lens's halve E, fourier's lower E by sqrt(2), "
                "which takes up to 2.5 to 3 times the rays of the one before once the samples' floors are passed), so "
                "a method can stop well before the budget.\n\n",
                o.scene.c_str(), camera.width, camera.height, double(cam.lens.focus_distance),
                describe_aperture(cam.lens.aperture_diameter, cam.fstop, cam.lens.blades, cam.lens.blade_rotation).c_str(), o.bounces, (unsigned long long)o.seed,
                budget);
  md << line;
  md << "Reference: " << reference_note << ".\n\n";
  md << "Errors against the reference, over the RGB channels of linear radiance:\n\n"
     << "- relMSE = mean over pixels and channels of (x - y)^2 / (y^2 + 0.01), x the render, y the reference;\n"
     << "- RMSE = sqrt(mean (x - y)^2); PSNR = 10 log10(1 / MSE) on values clamped to [0, 1];\n"
     << "- SSIM (Wang et al. 2004: 11x11 Gaussian window, sigma 1.5, C1 = 0.01^2, C2 = 0.03^2, valid windows) per "
        "channel on values clamped to [0, 1] and sRGB-encoded, averaged over R, G, B.\n\n"
     << "Time is each method's own render time (analysis, tracing, reconstruction or blur included), not the scene "
        "loading, not the error measurement. A method's error at time T is that of its last checkpoint at or "
        "before T: what stopping it then would show.\n\n";

  md << "## At the end of the budget\n\n| method | checkpoints | seconds | primary rays | relMSE | RMSE | PSNR (dB) | SSIM |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (const MethodRun& r : runs) {
    const Checkpoint& c = r.curve.checkpoints.back();
    std::snprintf(line, sizeof line, "| %s | %zu | %.3f | %llu | %.5g | %.5g | %.2f | %.4f |\n", r.curve.method.c_str(),
                  r.curve.checkpoints.size(), c.seconds, (unsigned long long)c.primary_rays, c.errors.relmse, c.errors.rmse,
                  c.errors.psnr, c.errors.ssim);
    md << line;
  }

  // Columns: the time each method stopped (its passes are what they are: between two of them a
  // method has only its earlier image), then fractions of the budget.
  std::vector<std::pair<double, std::string>> times;
  for (const MethodRun& r : runs) times.push_back({r.curve.checkpoints.back().seconds, "when " + r.curve.method + " stopped"});
  for (double f : {0.25, 0.5, 1.0}) times.push_back({f * budget, f == 1.0 ? "the budget" : fmt("%g", f) + " x the budget"});
  md << "\n## Equal-time relMSE\n\nEach method's relMSE at time T (its last checkpoint at or before T; — = none yet), "
        "and in brackets stratified's relMSE at T over the method's (the equal-time error ratio).\n\n| method |";
  for (const auto& [t, label] : times) md << " " << fmt("%.3f s", t) << " (" << label << ") |";
  md << "\n|---|";
  for (size_t i = 0; i < times.size(); ++i) md << "---|";
  md << "\n";
  for (const MethodRun& r : runs) {
    md << "| " << r.curve.method << " |";
    for (const auto& [t, label] : times) {
      const double e = relmse_at_time(r.curve, t);
      md << " " << fmt("%.5g", e);
      if (strat && &r != strat && std::isfinite(e)) md << " (" << fmt("%.3gx", relmse_at_time(strat->curve, t) / e) << ")";
      md << " |";
    }
    md << "\n";
  }

  // Thresholds that some method reaches within the budget.
  std::vector<double> thresholds;
  for (double e : {1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001, 0.0005, 0.0002, 0.0001}) {
    bool reached = false;
    for (const MethodRun& r : runs) reached |= std::isfinite(time_to_relmse(r.curve, e));
    if (reached) thresholds.push_back(e);
  }
  if (thresholds.size() > 6) thresholds.erase(thresholds.begin(), thresholds.end() - 6);
  md << "\n## Time to reach a relMSE (seconds; — = not within the budget)\n\n| method |";
  for (double e : thresholds) md << " " << fmt("%.3g", e) << " |";
  md << "\n|---|";
  for (size_t i = 0; i < thresholds.size(); ++i) md << "---|";
  md << "\n";
  for (const MethodRun& r : runs) {
    md << "| " << r.curve.method << " |";
    for (double e : thresholds) md << " " << fmt("%.3f", time_to_relmse(r.curve, e)) << " |";
    md << "\n";
  }
  if (strat) {
    md << "\nSpeedup against stratified (stratified's time / the method's time to the same relMSE; \"> x\" where "
          "stratified did not reach it within its "
       << fmt("%.3g", strat->curve.checkpoints.back().seconds) << " s):\n\n| method |";
    for (double e : thresholds) md << " " << fmt("%.3g", e) << " |";
    md << "\n|---|";
    for (size_t i = 0; i < thresholds.size(); ++i) md << "---|";
    md << "\n";
    for (const MethodRun& r : runs) {
      if (&r == strat) continue;
      md << "| " << r.curve.method << " |";
      for (double e : thresholds) {
        const double tm = time_to_relmse(r.curve, e), ts = time_to_relmse(strat->curve, e);
        if (!std::isfinite(tm)) md << " — |";
        else if (std::isfinite(ts)) md << " " << fmt("%.3gx", ts / tm) << " |";
        else md << " > " << fmt("%.3gx", strat->curve.checkpoints.back().seconds / tm) << " |";
      }
      md << "\n";
    }
  }

  md << "\n## Plots\n\n";
  if (plot_note.empty())
    md << "![relMSE against time](error_vs_time.png)\n\n![relMSE against primary rays](error_vs_rays.png)\n";
  else
    md << "Plots " << plot_note << ".\n";

  md << "\n## Where the methods differ most\n\nEach strip: reference";
  for (const MethodRun& r : runs) md << ", " << r.curve.method;
  md << " (each method's last checkpoint, display-encoded, scaled " << scale << "x).\n\n";
  for (size_t i = 0; i < crops.size(); ++i) {
    const CropRegion& c = crops[i];
    md << "### Crop " << i + 1 << ": pixels (" << c.x << ", " << c.y << ") to (" << c.x + c.size << ", " << c.y + c.size
       << ")\n\n![crop " << i + 1 << "](crop_" << i + 1 << ".png)\n\n| method | relMSE in the crop |\n|---|---|\n";
    for (size_t m = 0; m < runs.size(); ++m)
      md << "| " << runs[m].curve.method << " | " << fmt("%.5g", window_relmse(finals[m], ref.rgb, c)) << " |\n";
    md << "\n";
  }
  md << "Files: `errors.csv` (" << kErrorCsvHeader << "), `METHOD.exr` and `METHOD.png` (each method's last "
        "checkpoint; the EXR header's primaryRays is the CSV's last row), `reference.png`.\n";
  outputs.write((dir / "summary.md").string(), [&](const std::string& to) { write_text_file(to, md.str()); });
  outputs.commit();

  if (!o.quiet)
    for (const auto& [t, label] : times) {
      std::printf("relMSE at %.3f s (%s):", t, label.c_str());
      for (const MethodRun& r : runs)
        std::printf(" %s %s;", r.curve.method.c_str(), format_figure("%.5g", relmse_at_time(r.curve, t), "n/a").c_str());
      std::printf("\n");
    }
  std::printf("summary: %s\n", (dir / "summary.md").string().c_str());
  return 0;
}

}  // namespace fdof::cli
