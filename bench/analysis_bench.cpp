// The analysis at interactive speed: the whole analysis (depth map included) at 1280x720 on the
// kitchen, against a one-sample-per-pixel pinhole render of the same scene, in one run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>
#include <cstdio>
#include <ctime>
#include <string>

#include "bench/bench_util.h"
#include "core/analysis.h"
#include "core/setup.h"

namespace fdof::bench {

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

void bench_analysis(const std::string& scene_path, int grid);

void bench_analysis(const std::string& scene_path) {
  bench_analysis(scene_path, 4);
  bench_analysis(scene_path, 8);
}

void bench_analysis(const std::string& scene_path, int grid) {
  const Scene scene = load_scene(scene_path);
  const auto context = make_scene_context(scene);
  CameraSettings settings;
  settings.width = 1280;
  settings.height = 720;
  const ResolvedCamera cam = resolve_camera(scene, *context, settings);
  AnalysisParams params;
  params.grid = grid;
  // The whole analysis: a cache that keeps the pyramids and the scratch memory, not the pose.
  AnalysisCache cache;
  cache.keep_pose = false;
  const auto t_cold = Clock::now();
  AnalysisMaps maps = analyze(*context, cam.camera, params, cache);
  const double cold = seconds_since(t_cold);
  std::vector<double> warm, warm_cpu;
  // Per stage, the median over the calls of its wall and CPU seconds.
  std::vector<std::vector<double>> stage_wall, stage_cpu;
  const double load_before = load_average();
  for (int i = 0; i < 7; ++i) {
    const auto t0 = Clock::now();
    const double c0 = process_cpu_seconds();
    maps = analyze(*context, cam.camera, params, cache);
    warm_cpu.push_back(process_cpu_seconds() - c0);
    warm.push_back(seconds_since(t0));
    stage_wall.resize(maps.stages.size());
    stage_cpu.resize(maps.stage_cpu_seconds.size());
    for (size_t s = 0; s < maps.stages.size(); ++s) stage_wall[s].push_back(maps.stages[s].seconds);
    for (size_t s = 0; s < maps.stage_cpu_seconds.size(); ++s) stage_cpu[s].push_back(maps.stage_cpu_seconds[s].seconds);
  }
  // The viewer's focus drag: the pose kept, a new focus each call (0.7 to 1.3 times the scene's).
  AnalysisCache drag_cache;
  AnalysisMaps drag = analyze(*context, cam.camera, params, drag_cache);
  std::vector<double> drag_wall, drag_cpu;
  for (int i = 0; i < 7; ++i) {
    Camera c = cam.camera;
    c.focus_distance *= 0.7f + 0.1f * float(i);
    const auto t0 = Clock::now();
    const double c0 = process_cpu_seconds();
    drag = analyze(*context, c, params, drag_cache);
    drag_cpu.push_back(process_cpu_seconds() - c0);
    drag_wall.push_back(seconds_since(t0));
  }
  // A slider's drag: each call 2% farther than the one before, as the viewer's worker sees the
  // focus move between two analyses; the kept per-pixel texture reads then serve most pixels.
  std::vector<double> slide_wall;
  for (int i = 0; i < 7; ++i) {
    Camera c = cam.camera;
    c.focus_distance *= std::pow(1.02f, float(i + 1));
    const auto t0 = Clock::now();
    analyze(*context, c, params, drag_cache);
    slide_wall.push_back(seconds_since(t0));
  }
  const double load_after = load_average();
  std::vector<double> pinhole;
  Camera pin = cam.camera;
  pin.aperture_radius = 0.0f;
  RenderParams rp;
  rp.width = 1280;
  rp.height = 720;
  rp.spp = 1;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = Clock::now();
    StratifiedRender r(*context, pin, rp);
    r.add_samples(1);
    pinhole.push_back(seconds_since(t0));
  }
  const double px = 1280.0 * 720.0;
  const double maps_bytes = double(analysis_layers(maps).size()) * 4.0;  // float per pixel per layer
  std::printf("analysis, %s at 1280x720, grid %d, %d spectrum samples, all cores:\n", scene_path.c_str(), params.grid,
              params.spectrum_samples);
  std::printf("  first call (texture pyramids built): %.1f ms; later calls (median of 7): %.1f ms wall (target 33 ms), "
              "%.1f ms process CPU; load average %.2f before, %.2f after\n",
              cold * 1e3, median(warm) * 1e3, median(warm_cpu) * 1e3, load_before, load_after);
  std::printf("  stages (median of 7), wall / CPU ms:");
  for (size_t s = 0; s < maps.stages.size() && s < stage_wall.size(); ++s)
    std::printf(" %s %.1f / %.1f", maps.stages[s].name.c_str(), median(stage_wall[s]) * 1e3,
                s < stage_cpu.size() ? median(stage_cpu[s]) * 1e3 : 0.0);
  std::printf("\n  rays: %llu (depth stage %llu, the map %s; shadow %llu)\n", (unsigned long long)maps.analysis_rays,
              (unsigned long long)maps.depth_rays, maps.depth_drawn ? "rasterized, the cells traced" : "traced",
              (unsigned long long)(maps.analysis_rays - maps.depth_rays));
  std::printf("  one-sample-per-pixel pinhole render (median of 3): %.1f ms; analysis / render = %.2f (target <= 1)\n",
              median(pinhole) * 1e3, median(warm) / median(pinhole));
  std::printf("  memory: maps %.0f B/pixel (7 float layers), transient %.1f B/pixel measured (budget 64)\n", maps_bytes,
              double(maps.transient_bytes) / px);
  std::printf("  focus drag, pose kept (median of 7): %.1f ms wall, %.1f ms process CPU; stages:", median(drag_wall) * 1e3,
              median(drag_cpu) * 1e3);
  for (const StageTime& st : drag.stages) std::printf(" %s", st.name.c_str());
  std::printf("; %llu rays; memory: transient and the kept depth map %.1f B/pixel\n", (unsigned long long)drag.analysis_rays,
              double(drag.transient_bytes) / px);
  std::printf("  focus drag in a slider's steps (2%% farther a call, median of 7): %.1f ms wall\n", median(slide_wall) * 1e3);
}

}  // namespace fdof::bench
