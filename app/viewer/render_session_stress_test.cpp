// The viewer's render worker under a user who never stops moving the controls: a thousand
// random parameter changes while it renders, at the pace of frames or faster. Nothing may
// crash (the sanitizer builds run this too), deadlock (every wait has a deadline) or leak.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <random>
#include <thread>

#include "app/viewer/render_session.h"
#include "core/setup.h"

using namespace fdof::view;

namespace {

bool all_finite(const fdof::Image& image) {
  for (float v : image.pixels)
    if (!std::isfinite(v)) return false;
  return true;
}

// Every parameter the viewer's panel can change, drawn over (and past) its slider's range.
RenderRequest random_request(const fdof::ResolvedCamera& cam, std::mt19937& rng) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const auto log_uniform = [&](float lo, float hi) { return lo * std::pow(hi / lo, unit(rng)); };
  const int width = 24 + int(rng() % 41), height = 18 + int(rng() % 31);
  fdof::LensSettings lens = cam.lens;
  lens.focus_distance = log_uniform(0.01f, 1000.0f);
  lens.aperture_diameter = rng() % 8 == 0 ? 0.0f : log_uniform(1e-4f, 2.0f);
  lens.blades = rng() % 3 == 0 ? 0 : 3 + int(rng() % 10);
  lens.blade_rotation = 360.0f * unit(rng);
  RenderRequest r;
  r.camera = fdof::make_camera(cam.scene_camera, width, height, lens);
  r.params.width = width;
  r.params.height = height;
  r.params.spp = 1 + int(rng() % 64);
  r.params.bounces = int(rng() % 3);
  r.params.seed = rng() % 1000;
  r.params.threads = std::getenv("ONE_THREAD") ? 1 : 0;  // ThreadSanitizer runs: see scripts/sanitize.sh
  r.method = rng() % 2 ? fdof::Method::fourier : fdof::Method::stratified;
  r.fourier.analysis.target_error = log_uniform(0.02f, 0.8f);
  r.fourier.analysis.max_image_spp = log_uniform(1.0f / 256.0f, 64.0f);
  r.fourier.analysis.max_lens_spp = 1 + int(rng() % 1024);
  r.metadata.focus_distance = lens.focus_distance;
  return r;
}

}  // namespace

TEST(RenderSessionStress, AThousandRandomChangesWhileRenderingEndOnTheLastRequest) {
  const fdof::Scene scene = fdof::load_scene(FDOF_SOURCE_DIR "/assets/scenes/cubes/cubes.gltf");
  const std::unique_ptr<fdof::SceneContext> context = fdof::make_scene_context(scene);
  const fdof::ResolvedCamera cam = fdof::resolve_camera(scene, *context, fdof::CameraSettings{.width = 48, .height = 36});
  std::mt19937 rng(20261213);
  RenderSession session(*context);
  RenderRequest last;
  uint64_t generation = 0, snapshots = 0, stale = 0;
  for (int change = 0; change < 1000; ++change) {
    if (change % 5 == 4 && generation > 0) {
      session.set_max_spp(1 + int(rng() % 128));  // the stratified budget slider, no restart
    } else {
      last = random_request(cam, rng);
      const uint64_t g = session.restart(last);
      ASSERT_GT(g, generation);
      generation = g;
    }
    // As the UI thread does each frame: take what was published, drop what is stale.
    if (auto snap = session.take_snapshot()) {
      ++snapshots;
      ASSERT_LE(snap->generation, session.generation());
      if (snap->generation != session.generation()) ++stale;
      ASSERT_TRUE(all_finite(snap->result.beauty)) << "generation " << snap->generation;
    }
    ASSERT_EQ(session.error(), "") << "after change " << change;
    // Mostly faster than frames; now and then a pause long enough for passes to publish.
    const int pause_us = change % 25 == 24 ? 20000 + int(rng() % 40000) : int(rng() % 3000);
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us));
  }
  // The last request renders to its end, within a deadline (a deadlock fails here). It is kept
  // small, and the deadline is 10x longer under a sanitizer, which slows the render 5-15x.
  last.params.spp = 4;
  last.fourier.analysis.target_error = 0.4f;
  last.fourier.analysis.max_image_spp = std::min(last.fourier.analysis.max_image_spp, 4.0f);
  last.fourier.analysis.max_lens_spp = std::min(last.fourier.analysis.max_lens_spp, 64);
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  const auto deadline = std::chrono::seconds(600);
#else
  const auto deadline = std::chrono::seconds(60);
#endif
  const uint64_t g = session.restart(last);
  std::optional<Snapshot> final_snapshot;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < deadline) {
    if (auto snap = session.take_snapshot(); snap && snap->generation == g && snap->finished) {
      final_snapshot = std::move(snap);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_TRUE(final_snapshot) << "the last request did not finish within " << deadline.count() << " s";
  EXPECT_EQ(session.error(), "");
  EXPECT_EQ(final_snapshot->result.beauty.width, last.params.width);
  EXPECT_EQ(final_snapshot->method, last.method);
  EXPECT_FLOAT_EQ(final_snapshot->metadata.focus_distance, last.metadata.focus_distance);
  EXPECT_TRUE(all_finite(final_snapshot->result.beauty));
  if (final_snapshot->maps)
    for (const auto& [name, layer] : *final_snapshot->maps) EXPECT_TRUE(all_finite(layer.image)) << name;
  std::printf("1000 changes: %llu snapshots taken, %llu of them stale and dropped\n",
              (unsigned long long)snapshots, (unsigned long long)stale);
}
