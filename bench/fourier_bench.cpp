// The paper's Figs. 8 and 9 in wall-clock time: the adaptive renderer against stratified
// sampling at the same error, at 640x480, direct lighting only (as in the paper's figures).
// For each scene: fourier's image samples, primary rays and stage seconds; the stratified
// rays and seconds needed to reach fourier's relMSE (log-log interpolation between doubling
// sample counts, up to a quarter of the reference's), against one high-count stratified
// reference; the speedups.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "bench/bench_util.h"
#include "core/adaptive.h"
#include "core/metrics.h"
#include "core/render_output.h"
#include "core/setup.h"

namespace fdof::bench {
namespace {

struct Point {
  double rays = 0, seconds = 0, relmse = 0;
};

// Rays and seconds at which the stratified curve reaches `target` relMSE, interpolating
// log-log between its points; extrapolated from the last two when out of range.
Point stratified_at(const std::vector<Point>& curve, double target) {
  size_t i = 1;
  while (i + 1 < curve.size() && curve[i].relmse > target) ++i;
  const Point& a = curve[i - 1];
  const Point& b = curve[i];
  const double t = (std::log(target) - std::log(a.relmse)) / (std::log(b.relmse) - std::log(a.relmse));
  Point p;
  p.relmse = target;
  p.rays = std::exp(std::log(a.rays) + t * (std::log(b.rays) - std::log(a.rays)));
  p.seconds = std::exp(std::log(a.seconds) + t * (std::log(b.seconds) - std::log(a.seconds)));
  return p;
}

// The first image as a user of the command line meets it: `fdof render` in a process of its own
// (the scene loaded, its BVH and texture pyramids built, the memory all fresh), stopped after the
// first pass. Returns the render's own total (analysis, first pass, reconstruction) and the
// process's wall time, launch to EXR written; `env` goes before the command. Negative where the
// run failed.
std::pair<double, double> first_image_in_new_process(const std::string& scene, const std::string& env) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fdof_bench_first_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string stats = (dir / "stats.json").string(), exr = (dir / "first.exr").string();
  const std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(FDOF_CLI_PATH) + " render '" + scene +
                          "' --width 640 --height 480 --method fourier --target-error 1.6 --bounces 0 --quiet --stats '" +
                          stats + "' -o '" + exr + "' > /dev/null 2>&1";
  const auto t0 = Clock::now();
  const int status = std::system(cmd.c_str());
  const double wall = seconds_since(t0);
  std::ifstream in(stats);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  std::filesystem::remove_all(dir);
  if (status != 0 || j.is_discarded() || !j.contains("seconds")) return {-1.0, -1.0};
  return {j["seconds"]["total"].get<double>(), wall};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? -1.0 : v[v.size() / 2];
}

void bench_scene(const std::string& path, int reference_spp, float target_error) {
  const Scene scene = load_scene(path);
  const auto context = make_scene_context(scene);
  CameraSettings settings;
  settings.width = 640;
  settings.height = 480;
  const Camera camera = resolve_camera(scene, *context, settings).camera;
  RenderParams params;
  params.width = camera.width;
  params.height = camera.height;
  params.bounces = 0;
  params.seed = 977;
  params.spp = reference_spp;
  const Image reference = beauty_rgb(render_stratified(*context, camera, params).beauty);

  FourierParams fp;
  fp.analysis.target_error = target_error;
  fp.bounces = 0;
  // The first full image: the analysis, the first pass and its reconstruction.
  double first_image = 0.0;
  {
    FourierRender first(*context, camera, fp);
    first.run_pass();
    first_image = first.result().stats.total_seconds;
  }
  // As the viewer sees it after a camera move: the scene's texture pyramids kept (its cache,
  // like the BVH), the pose traced anew.
  double first_image_warm = 0.0;
  {
    AnalysisCache cache;
    cache.keep_pose = false;
    {
      // The viewer has rendered before a camera move: its caches and its memory are warm.
      FourierRender prime(*context, camera, fp, &cache);
      prime.run_pass();
      prime.result();
    }
    FourierRender first(*context, camera, fp, &cache);
    first.run_pass();
    const RenderStats st = first.result().stats;
    first_image_warm = st.total_seconds;
  }
  // Timed as the stratified renders are, with the process's memory warm (they follow the
  // reference): the second of two renders. The first is printed too: the memory it needs beyond
  // what the reference and the first images left is touched for the first time, at about 9 us
  // a page on these machines (core/memory.h).
  double first_render_seconds = 0.0;
  {
    FourierRender cold(*context, camera, fp);
    cold.run();
    first_render_seconds = cold.result().stats.total_seconds;
  }
  FourierRender render(*context, camera, fp);
  render.run();
  const RenderResult f = render.result();
  const double f_err = relative_mse(beauty_rgb(f.beauty), reference);
  const RenderStats& fs = f.stats;

  // Stratified at doubling counts, one progressive render.
  params.seed = 5;
  StratifiedRender strat(*context, camera, params);
  std::vector<Point> curve;
  for (int spp = 1; spp <= reference_spp / 4; spp *= 2) {
    strat.add_samples(spp - strat.samples_done());
    const RenderResult r = strat.result();
    curve.push_back({double(r.stats.rays.camera), r.stats.total_seconds, relative_mse(beauty_rgb(r.beauty), reference)});
    if (curve.back().relmse < f_err && curve.size() >= 2) break;
  }
  const Point s = stratified_at(curve, f_err);
  const std::string name = std::filesystem::path(path).stem().string();
  std::printf("%-10s fourier E %.3g: relMSE %.5f, %llu image samples, %.3g primary rays, %.2f s (analysis %.3f, placement %.3f, "
              "trace %.2f, reconstruction %.3f)\n",
              name.c_str(), double(target_error), f_err, (unsigned long long)fs.image_samples, double(fs.rays.camera),
              fs.total_seconds, fs.stage_seconds("analysis"), fs.stage_seconds("placement"), fs.stage_seconds("trace"),
              fs.stage_seconds("reconstruction"));
  std::printf("%-10s the same render, the scene's first whole fourier render in the process: %.2f s\n", name.c_str(),
              first_render_seconds);
  std::printf("%-10s first full image after %.3f s (analysis, first pass at E %.2g, reconstruction); %.3f s with the "
              "scene's texture pyramids and the memory of a render before kept (the viewer after a camera move)\n",
              name.c_str(), first_image, double(fp.first_pass_error), first_image_warm);
  // Interleaved, so that a slow phase of the machine falls on both.
  std::vector<double> huge_total, huge_wall, small_total, small_wall;
  for (int r = 0; r < 5; ++r) {
    const auto [ht, hw] = first_image_in_new_process(path, "");
    const auto [st, sw] = first_image_in_new_process(path, "GLIBC_TUNABLES=glibc.malloc.hugetlb=0");
    huge_total.push_back(ht);
    huge_wall.push_back(hw);
    small_total.push_back(st);
    small_wall.push_back(sw);
  }
  std::printf("%-10s first full image in a process of its own (`fdof render --target-error 1.6`, median of 5): %.3f s, "
              "%.2f s from launch to the EXR written; with 4 KiB pages only (core/memory.h): %.3f s, %.2f s\n",
              name.c_str(), median(huge_total), median(huge_wall), median(small_total), median(small_wall));
  std::printf("%-10s stratified to the same relMSE: %.3g primary rays, %.2f s%s\n", name.c_str(), s.rays, s.seconds,
              curve.back().relmse > f_err ? " (extrapolated)" : "");
  std::printf("%-10s speedup: %.2fx in primary rays, %.2fx in wall-clock time (reference %d spp)\n", name.c_str(),
              s.rays / double(fs.rays.camera), s.seconds / fs.total_seconds, reference_spp);
  std::fflush(stdout);
}

}  // namespace

void bench_fourier(const std::string& root, const std::string& shared) {
  std::printf("\n== adaptive (fourier) against stratified at equal relMSE, 640x480, direct lighting ==\n");
  // The reference's own noise adds to every relMSE measured against it, so each scene's is
  // converged well past the error compared: 512 spp left the kitchen a relMSE of about 0.009, a
  // third of fourier's 0.024 then (0.016 against 2048 spp).
  for (const auto& [scene, reference_spp] : {std::pair{"cubes", 1024}, std::pair{"snooker", 512}, std::pair{"kitchen", 2048}})
    bench_scene(root + "/assets/scenes/" + scene + "/" + scene + ".gltf", reference_spp, 0.1f);
  const std::string helmet = shared + "/scenes/damaged-helmet/HelmetRow.gltf";
  if (std::filesystem::exists(helmet)) bench_scene(helmet, 512, 0.1f);
}

}  // namespace fdof::bench
