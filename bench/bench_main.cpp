// `make bench`: the renderer's Embree query rate against a bare loop issuing the very same
// queries (recorded from the renderer, replayed without shading, sampling or bookkeeping),
// in one run on the kitchen scene at 640x480. The ratio is the renderer's efficiency.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <string>

#include "bench/bench_util.h"
#include "core/memory.h"
#include "core/render.h"
#include "core/setup.h"

using namespace fdof;
using namespace fdof::bench;

namespace {

// Replays the log in chunks on all cores; returns seconds. `sink` keeps the work observable.
double replay(const RayTracer& tracer, const std::vector<LoggedRay>& rays, uint64_t& sink) {
  // Chunk boundaries never split a packet.
  std::vector<size_t> starts;
  for (size_t i = 0; i < rays.size();) {
    starts.push_back(i);
    size_t end = std::min(rays.size(), i + 4096);
    while (end < rays.size() && rays[end].kind == LoggedRay::packet16 && rays[end].lane_count == 0) ++end;
    i = end;
  }
  starts.push_back(rays.size());
  std::atomic<uint64_t> hits{0};
  const auto t0 = Clock::now();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, starts.size() - 1), [&](const tbb::blocked_range<size_t>& r) {
    set_ftz_daz();
    uint64_t local = 0;
    RayPacket16 packet;
    Hit hit16[16];
    for (size_t c = r.begin(); c != r.end(); ++c) {
      for (size_t i = starts[c]; i < starts[c + 1];) {
        const LoggedRay& ray = rays[i];
        if (ray.kind == LoggedRay::packet16) {
          const int n = std::max<int>(1, ray.lane_count);
          packet.active = n;
          for (int k = 0; k < n; ++k) {
            packet.origin[k] = rays[i + k].origin;
            packet.direction[k] = rays[i + k].direction;
            packet.tmin[k] = rays[i + k].tmin;
          }
          tracer.intersect16(packet, hit16);
          for (int k = 0; k < n; ++k) local += hit16[k].valid();
          i += size_t(n);
        } else if (ray.kind == LoggedRay::shadow) {
          local += tracer.occluded(ray.origin, ray.direction, ray.tmin, ray.tmax);
          ++i;
        } else {
          local += tracer.intersect(ray.origin, ray.direction, ray.tmin, ray.tmax).valid();
          ++i;
        }
      }
    }
    hits += local;
  });
  sink += hits;
  return seconds_since(t0);
}

void bench_ray_rate(const std::string& scene_path) {
  const Scene scene = load_scene(scene_path);
  const auto context = make_scene_context(scene);
  CameraSettings settings;
  settings.width = 640;
  settings.height = 480;
  const ResolvedCamera cam = resolve_camera(scene, *context, settings);
  RenderParams params;
  params.width = 640;
  params.height = 480;
  params.bounces = 1;
  const int spp = 8;

  // 1. The renderer, timed: rate over the tracing pass only (the depth map is a separate stage).
  StratifiedRender timed(*context, cam.camera, params);
  const RayCounts before = timed.stats().rays;
  const double render_cpu0 = process_cpu_seconds();
  timed.add_samples(spp);
  const double render_cpu = process_cpu_seconds() - render_cpu0;
  RayCounts rays = timed.stats().rays;
  rays.camera -= before.camera;
  const double render_seconds = timed.stats().stage_seconds("trace");

  // 2. The same render again with every query logged (not timed), then the bare replay.
  StratifiedRender logged(*context, cam.camera, params);
  RayLog* log = make_ray_log();
  context->tracer->set_ray_log(log);
  logged.add_samples(spp);
  context->tracer->set_ray_log(nullptr);
  std::vector<LoggedRay> all = collect_ray_log(log);
  destroy_ray_log(log);
  uint64_t sink = 0;
  replay(*context->tracer, all, sink);  // warm-up
  const double bare_cpu0 = process_cpu_seconds();
  const double bare_seconds = replay(*context->tracer, all, sink);
  const double bare_cpu = process_cpu_seconds() - bare_cpu0;

  const double queries = double(rays.total());
  size_t triangles = 0;
  for (const Mesh& m : scene.meshes) triangles += m.triangles.size();
  std::printf("ray rate, %s (%zu triangles), 640x480, %d spp, 1 bounce, all cores:\n", scene_path.c_str(), triangles, spp);
  std::printf("  renderer queries: %.0f camera + %.0f shadow + %.0f bounce = %.3g in %.3f s: %.2f M queries/s\n",
              double(rays.camera), double(rays.shadow), double(rays.bounce), queries, render_seconds,
              queries / render_seconds * 1e-6);
  std::printf("  bare replay of the logged queries: %.3g in %.3f s: %.2f M queries/s\n", double(all.size()), bare_seconds,
              double(all.size()) / bare_seconds * 1e-6);
  std::printf("  renderer / bare rate: %.1f%% (target >= 60%%)   [checksum %llu]\n",
              100.0 * (queries / render_seconds) / (double(all.size()) / bare_seconds), (unsigned long long)sink);

  // Detail, measured after the figures above: the same ratio in process CPU time, and the bare
  // rate of each kind of query replayed on its own.
  std::printf("  in process CPU time: renderer %.3f s, bare %.3f s: renderer / bare rate %.1f%% (load average %.2f)\n",
              render_cpu, bare_cpu, 100.0 * (queries / render_cpu) / (double(all.size()) / bare_cpu), load_average());
  const struct {
    LoggedRay::Kind kind;
    const char* name;
  } kinds[] = {{LoggedRay::packet16, "camera (16-ray packets)"}, {LoggedRay::shadow, "shadow"}, {LoggedRay::closest, "bounce"}};
  for (const auto& k : kinds) {
    std::vector<LoggedRay> subset;
    for (const LoggedRay& r : all)
      if (r.kind == k.kind) subset.push_back(r);
    const double t = replay(*context->tracer, subset, sink);
    std::printf("  bare %s alone: %.3g in %.3f s: %.2f M queries/s\n", k.name, double(subset.size()), t,
                double(subset.size()) / t * 1e-6);
  }
}

}  // namespace

namespace fdof::bench {
void bench_analysis(const std::string& scene_path);
void bench_fourier(const std::string& root, const std::string& shared);
}

int main(int argc, char** argv) {
  fdof::use_transparent_huge_pages(argv);
  fdof::keep_freed_memory_for_reuse();
  const std::string root = FDOF_SOURCE_DIR;
  if (argc > 1 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::printf(
        "usage: fdof_bench [SCENE]          the ray rate and the analysis on SCENE (default: the kitchen), then the\n"
        "                                   method comparison (make bench runs this)\n"
        "       fdof_bench analysis [SCENE] the analysis alone, at 1280x720\n"
        "       fdof_bench fourier          the method comparison alone (cubes, snooker, kitchen, HelmetRow at 640x480)\n");
    return 0;
  }
  // `fdof_bench fourier` runs the method comparison alone.
  // `fdof_bench analysis [SCENE]` the analysis alone.
  const bool fourier_only = argc > 1 && std::string(argv[1]) == "fourier";
  const bool analysis_only = argc > 1 && std::string(argv[1]) == "analysis";
  const int scene_arg = analysis_only ? 2 : 1;
  const std::string scene = argc > scene_arg && !fourier_only ? argv[scene_arg] : root + "/assets/scenes/kitchen/kitchen.gltf";
  try {
    if (fourier_only) {
      fdof::bench::bench_fourier(root, FDOF_SHARED_DIR);
      return 0;
    }
    if (analysis_only) {
      fdof::bench::bench_analysis(scene);
      return 0;
    }
    bench_ray_rate(scene);
    fdof::bench::bench_analysis(scene);
    fdof::bench::bench_fourier(root, FDOF_SHARED_DIR);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fdof_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
