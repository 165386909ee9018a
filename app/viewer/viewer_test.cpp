#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include "app/viewer/script.h"
#include "app/viewer/render_session.h"
#include "app/viewer/ui.h"
#include "app/viewer/views.h"

using namespace fdof::view;

TEST(Script, ParsesEveryCommand) {
  auto p = parse_script_line("set focus 2.5", 3);
  ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::set); EXPECT_EQ(p.command->key, "focus");
  EXPECT_DOUBLE_EQ(p.command->value, 2.5); EXPECT_EQ(p.command->line, 3);
  p = parse_script_line("  set blades 6  # hexagon");
  ASSERT_TRUE(p.command); EXPECT_EQ(p.command->value, 6);
  p = parse_script_line("view depth"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::view);
  p = parse_script_line("click 320 240"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->x, 320); EXPECT_EQ(p.command->y, 240);
  p = parse_script_line("wait passes 4"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::wait_passes); EXPECT_EQ(p.command->value, 4);
  p = parse_script_line("wait seconds 0.5"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::wait_seconds);
  p = parse_script_line("screenshot out/a.PNG"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->path, "out/a.PNG");
  p = parse_script_line("export x.exr"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::export_exr);
  p = parse_script_line("quit"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::quit);
  p = parse_script_line("set aperture 0"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->value, 0);
  p = parse_script_line("open a/b.gltf"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::open); EXPECT_EQ(p.command->path, "a/b.gltf");
  p = parse_script_line("reference r.exr"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::reference);
  p = parse_script_line("method fourier"); ASSERT_TRUE(p.command); EXPECT_EQ(p.command->op, ScriptOp::method); EXPECT_EQ(p.command->key, "fourier");
  p = parse_script_line("set target-error 0.1"); ASSERT_TRUE(p.command); EXPECT_DOUBLE_EQ(p.command->value, 0.1);
  for (const char* v : {"coc", "bandwidth", "density", "lens", "occlusion", "samples", "rays"}) {
    p = parse_script_line(std::string("view ") + v); ASSERT_TRUE(p.command) << v;
  }
}

TEST(Script, BlankAndCommentLinesAreNothing) {
  for (const char* l : {"", "   ", "# comment", "  # x y z", "\t"}) {
    auto p = parse_script_line(l);
    EXPECT_FALSE(p.command) << l;
    EXPECT_TRUE(p.error.empty()) << l;
  }
}

TEST(Script, RejectsBadLines) {
  for (const char* l : {"jump", "set focus", "set focus -1", "set focus 0", "set focus 2x", "set fstop 0",
                        "set blades 2", "set blades 13", "set blades 4.5", "set aperture -0.1", "set zoom 2",
                        "view normals", "view", "click 1", "click -1 3", "click 1.5 2", "wait passes 0",
                        "wait passes", "wait minutes 3", "wait seconds -1", "screenshot a.jpg", "export a.png",
                        "export", "quit now", "set focus nan", "set focus inf", "method", "method magic",
                        "method fourier now", "set target-error 0", "reference", "reference a.png", "view normals2"}) {
    auto p = parse_script_line(l);
    EXPECT_FALSE(p.command) << l;
    EXPECT_FALSE(p.error.empty()) << l;
  }
}

TEST(Script, FileErrorsNameFileAndLine) {
  try {
    parse_script("set focus 1\n\n# c\nbogus 3\n", "s.txt");
    FAIL();
  } catch (const ScriptError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("script s.txt:4: error: ", 0), 0u) << e.what();
  }
  auto cmds = parse_script("set focus 1\r\n\nwait passes 2\nquit", "s");
  ASSERT_EQ(cmds.size(), 3u);
  EXPECT_EQ(cmds[1].line, 3);
  EXPECT_EQ(cmds[2].line, 4);
}

struct FakeHost : ScriptHost {
  std::vector<std::string> log;
  int passes = 0;
  std::string set_parameter(const std::string& k, double v) override { log.push_back("set " + k + " " + std::to_string(int(v))); return ""; }
  std::string set_method(const std::string& m) override { log.push_back("method " + m); return ""; }
  std::string open_scene(const std::string& p) override { log.push_back("open " + p); return ""; }
  std::string load_reference(const std::string& p) override { log.push_back("reference " + p); return ""; }
  std::string set_view(const std::string& n) override { log.push_back("view " + n); return ""; }
  std::string click(int x, int y) override { log.push_back("click"); return x > 10 ? "no surface" : ""; (void)y; }
  bool passes_reached(int n) override { return passes >= n; }
  std::string screenshot(const std::string& p, int) override { log.push_back("shot " + p); return ""; }
  std::string export_exr(const std::string& p, int) override { log.push_back("export " + p); return ""; }
  void quit() override { log.push_back("quit"); }
};

TEST(Script, RunnerAdvancesOneCommandPerStepAndWaits) {
  ScriptRunner r("f", parse_script("set focus 2\nwait passes 3\nwait seconds 1\nscreenshot a.png\nclick 20 0\nquit\n", "f"));
  FakeHost h;
  EXPECT_EQ(r.step(h, 0.0), ""); EXPECT_EQ(h.log.size(), 1u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(r.step(h, 0.1), "");  // waiting for passes
  EXPECT_EQ(h.log.size(), 1u);
  h.passes = 3;
  EXPECT_EQ(r.step(h, 0.2), "");  // wait passes done
  EXPECT_EQ(r.step(h, 0.3), "");  // wait seconds starts at 0.3
  EXPECT_EQ(r.step(h, 1.2), "");
  EXPECT_EQ(h.log.size(), 1u);
  EXPECT_EQ(r.step(h, 1.31), "");  // 1.01 s elapsed -> done
  EXPECT_EQ(r.step(h, 1.4), "");
  EXPECT_EQ(h.log.back(), "shot a.png");
  EXPECT_EQ(r.step(h, 1.5), "script f:5: error: no surface");
  EXPECT_FALSE(r.done());
  EXPECT_EQ(r.step(h, 1.6), "");
  EXPECT_EQ(h.log.back(), "quit");
  EXPECT_TRUE(r.done());
}

TEST(Script, WaitFileHoldsUntilTheFileExistsOrTheTimeoutPasses) {
  const std::string flag = ::testing::TempDir() + "fdof_wait_file_flag";
  std::filesystem::remove(flag);
  ScriptRunner r("f", parse_script("wait file " + flag + " 5\nquit\nwait file " + flag + ".never 2\n", "f"));
  FakeHost h;
  EXPECT_EQ(r.step(h, 10.0), "");
  EXPECT_EQ(r.step(h, 14.9), "");
  EXPECT_TRUE(h.log.empty());  // still waiting, within the timeout
  { std::ofstream(flag) << "ready"; }
  EXPECT_EQ(r.step(h, 15.0), "");  // the file is there: the wait is over
  EXPECT_EQ(r.step(h, 15.1), "");
  EXPECT_EQ(h.log.back(), "quit");
  EXPECT_EQ(r.step(h, 20.0), "");
  EXPECT_EQ(r.step(h, 22.5), "script f:3: error: '" + flag + ".never' did not appear within 2 s");
  std::filesystem::remove(flag);
  auto p = parse_script_line("wait file a/b.flag");
  ASSERT_TRUE(p.command);
  EXPECT_EQ(p.command->op, ScriptOp::wait_file);
  EXPECT_EQ(p.command->path, "a/b.flag");
  EXPECT_EQ(p.command->value, 120.0);
  for (const char* l : {"wait file", "wait file a 0", "wait file a -3", "wait file a b c"}) EXPECT_FALSE(parse_script_line(l).command) << l;
}

TEST(RenderSession, PassScheduleDoublesAndCaps) {
  std::vector<int> passes;
  for (int done = 0, n; (n = next_pass_samples(done, 1024)) > 0; done += n) passes.push_back(n);
  EXPECT_EQ(passes, (std::vector<int>{1, 1, 2, 4, 8, 16, 32, 64, 128, 256, 512}));
  passes.clear();
  for (int done = 0, n; (n = next_pass_samples(done, 10)) > 0; done += n) passes.push_back(n);
  EXPECT_EQ(passes, (std::vector<int>{1, 1, 2, 4, 2}));
  EXPECT_EQ(next_pass_samples(20, 10), 0);
}

TEST(Views, ZoomAboutKeepsAnchorFixed) {
  ImageViewport v;
  v.fit({340, 0}, {940, 720}, {640, 480});
  EXPECT_FLOAT_EQ(v.zoom, 940.0f / 640.0f);
  const glm::vec2 anchor(700, 300);
  const glm::vec2 before = v.to_image(anchor);
  v.zoom_about(anchor, 2.5f);
  const glm::vec2 after = v.to_image(anchor);
  EXPECT_NEAR(before.x, after.x, 1e-3); EXPECT_NEAR(before.y, after.y, 1e-3);
  v.one_to_one({340, 0}, {940, 720}, {640, 480});
  EXPECT_EQ(v.to_image({340 + 150, 120}), glm::vec2(0, 0));
  EXPECT_EQ(find_view("depth"), 1); EXPECT_EQ(find_view("x"), -1);
}

#include <chrono>
#include <thread>
#include "core/sampling.h"
#include "core/setup.h"

namespace {
struct CornellFixture {
  fdof::Scene scene = fdof::load_scene(FDOF_SHARED_DIR "/scenes/cornell-glb/cornell-box.glb");
  std::unique_ptr<fdof::SceneContext> context = fdof::make_scene_context(scene);
  fdof::ResolvedCamera cam = fdof::resolve_camera(scene, *context, fdof::CameraSettings{.width = 96, .height = 72});
  RenderRequest request(int spp, float focus) {
    RenderRequest r;
    fdof::LensSettings lens = cam.lens;
    lens.focus_distance = focus;
    r.camera = fdof::make_camera(cam.scene_camera, 96, 72, lens);
    r.params.width = 96; r.params.height = 72; r.params.spp = spp;
    r.params.threads = std::getenv("ONE_THREAD") ? 1 : 0;
    r.metadata.focus_distance = focus;
    return r;
  }
};
template <class Pred> std::optional<Snapshot> wait_for(RenderSession& s, Pred pred, double seconds = 20) {
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<Snapshot> last;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
    if (auto snap = s.take_snapshot()) { last = std::move(snap); if (pred(*last)) return last; }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return std::nullopt;
}
}  // namespace

TEST(RenderSession, ProgressivePassesMatchOneShotRender) {
  CornellFixture f;
  RenderSession session(*f.context);
  const uint64_t g = session.restart(f.request(8, 1.0f));
  auto snap = wait_for(session, [&](const Snapshot& s) { return s.generation == g && s.finished; });
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->passes, 4);  // 1 + 1 + 2 + 4
  EXPECT_EQ(snap->spp, 8);
  EXPECT_EQ(snap->metadata.focus_distance, 1.0f);
  fdof::RenderParams p = f.request(8, 1.0f).params;
  const fdof::RenderResult ref = fdof::render_stratified(*f.context, f.request(8, 1.0f).camera, p);
  double maxdiff = 0;
  for (size_t i = 0; i < ref.beauty.pixels.size(); ++i)
    maxdiff = std::max(maxdiff, double(std::fabs(ref.beauty.pixels[i] - snap->result.beauty.pixels[i])));
  EXPECT_LT(maxdiff, 1e-5);
  EXPECT_EQ(snap->primary_rays, ref.stats.rays.camera);
}

TEST(RenderSession, RapidRestartsEndOnTheLastGeneration) {
  CornellFixture f;
  RenderSession session(*f.context);
  uint64_t g = 0;
  for (int i = 0; i < 50; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    g = session.restart(f.request(1 << 16, 0.5f + 0.01f * float(i)));
    // restart never waits for the worker
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.01);
    session.take_snapshot();
    std::this_thread::sleep_for(std::chrono::milliseconds(i % 7));
  }
  auto snap = wait_for(session, [&](const Snapshot& s) { return s.generation == g && s.passes >= 3; });
  ASSERT_TRUE(snap);
  EXPECT_FLOAT_EQ(snap->metadata.focus_distance, 0.5f + 0.01f * 49);
  EXPECT_EQ(session.generation(), g);
  EXPECT_EQ(session.error(), "");
}

TEST(RenderSession, RaisingTheBudgetContinuesWithoutRestart) {
  CornellFixture f;
  RenderSession session(*f.context);
  const uint64_t g = session.restart(f.request(4, 1.0f));
  auto a = wait_for(session, [&](const Snapshot& s) { return s.finished; });
  ASSERT_TRUE(a);
  EXPECT_EQ(a->spp, 4);
  EXPECT_EQ(a->passes, 3);
  session.set_max_spp(16);
  auto b = wait_for(session, [&](const Snapshot& s) { return s.finished; });
  ASSERT_TRUE(b);
  EXPECT_EQ(b->generation, g);
  EXPECT_EQ(b->spp, 16);
  EXPECT_EQ(b->passes, 5);  // 4 + 4 + 8
}

TEST(RenderSession, DestroyingMidPassIsQuick) {
  CornellFixture f;
  auto session = std::make_unique<RenderSession>(*f.context);
  session->restart(f.request(1 << 16, 1.0f));
  ASSERT_TRUE(wait_for(*session, [](const Snapshot& s) { return s.passes >= 6; }));  // a 16+ spp pass in flight
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto t0 = std::chrono::steady_clock::now();
  session.reset();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
}

TEST(RenderSession, DepthRangeIgnoresMisses) {
  fdof::Image d(3, 1, 1);
  d.pixels = {2.0f, fdof::kMissDepth, 0.5f};
  EXPECT_EQ(depth_range(d), std::make_pair(0.5f, 2.0f));
  d.pixels = {fdof::kMissDepth, fdof::kMissDepth, fdof::kMissDepth};
  EXPECT_EQ(depth_range(d), std::make_pair(0.0f, 0.0f));
}

// Values typed into the lens sliders (Ctrl+click) are kept to a lens that renders: a user's
// review typed f/0 (an infinite aperture, a black frame) and focus 0 and -2 m.
TEST(Controls, TypedLensValuesAreKeptToALensThatRenders) {
  struct Case {
    float focus, fstop, want_focus, want_fstop;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (const Case& k : std::vector<Case>{{2.0f, 2.8f, 2.0f, 2.8f},
                                         {0.0f, 0.0f, 0.3f, kMinTypedFstop},
                                         {-2.0f, -1.0f, 0.3f, kMinTypedFstop},
                                         {nan, nan, 0.3f, ViewerControls().fstop},
                                         {inf, inf, 0.3f, ViewerControls().fstop},
                                         {1e12f, 1e6f, kMaxTypedFocus, kMaxTypedFstop},
                                         {1e-9f, 0.01f, kMinTypedFocus, kMinTypedFstop},
                                         {500.0f, 0.7f, 500.0f, 0.7f}}) {  // beyond the depth range: kept
    ViewerControls c;
    c.focus_m = k.focus;
    c.fstop = k.fstop;
    keep_lens_valid(c, 0.3f);
    EXPECT_EQ(c.focus_m, k.want_focus) << k.focus;
    EXPECT_EQ(c.fstop, k.want_fstop) << k.fstop;
  }
}

// A view's colour range says what its colours cannot: a constant map's value, data past the
// 1st to 99th percentile; and counts from 0 are on a linear scale where 0 and 1 differ (on the
// log scale the samples view used, both were its lowest colour).
TEST(RenderSession, MapLayersNoteConstantAndClippedData) {
  const MapLayer pinhole_coc = make_layer(fdof::Image(8, 8, 1, 0.0f), true);
  EXPECT_EQ(pinhole_coc.note, "every pixel 0");
  const MapLayer lens = make_layer(fdof::Image(8, 8, 1, 1.0f), true);
  EXPECT_EQ(lens.note, "every pixel 1");
  EXPECT_LT(lens.min, 1.0f);
  EXPECT_GT(lens.max, 1.0f);
  fdof::Image counts(100, 2, 1, 0.0f);
  for (int i = 0; i < 200; ++i) counts.pixels[size_t(i)] = float(i % 4);  // 0, 1, 2, 3 samples
  counts.pixels[0] = 256.0f;
  const MapLayer samples = make_layer(counts, false);
  EXPECT_EQ(samples.min, 0.0f);
  EXPECT_GE(samples.max, 3.0f);
  EXPECT_LT(samples.max, 256.0f);
  EXPECT_EQ(samples.note, "data 0 to 256, clipped");
}

TEST(RenderSession, FourierPassesPublishTheMapsAndMatchTheOneShotRender) {
  CornellFixture f;
  RenderSession session(*f.context);
  RenderRequest r = f.request(1, 1.0f);
  r.method = fdof::Method::fourier;
  r.params.bounces = 0;
  r.fourier.analysis.target_error = 0.2f;  // passes at 1.6, 1.13, 0.8, 0.57, 0.4, 0.28, 0.2
  const uint64_t g = session.restart(r);
  std::vector<int> passes_seen;
  auto snap = wait_for(session, [&](const Snapshot& s) {
    if (s.generation == g) passes_seen.push_back(s.passes);
    return s.generation == g && s.finished;
  }, 60);
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->passes, 7);
  EXPECT_FLOAT_EQ(snap->target_error, 0.2f);
  EXPECT_EQ(snap->method, fdof::Method::fourier);
  for (size_t i = 1; i < passes_seen.size(); ++i) EXPECT_GT(passes_seen[i], passes_seen[i - 1]);
  // Every map the views show, and the same file as `fdof render --method fourier`.
  ASSERT_TRUE(snap->maps);
  for (const char* layer : {"coc", "bandwidth", "density", "lens_spp", "lens_variance", "occlusion", "samples", "rays"}) {
    ASSERT_EQ(snap->maps->count(layer), 1u) << layer;
    EXPECT_EQ(snap->maps->at(layer).image.width, 96) << layer;
    EXPECT_GE(snap->maps->at(layer).max, snap->maps->at(layer).min) << layer;
  }
  EXPECT_EQ(snap->extra_layers().size(), 8u);
  double counted = 0.0, rays_counted = 0.0;
  for (float v : snap->maps->at("samples").image.pixels) counted += v;
  for (float v : snap->maps->at("rays").image.pixels) rays_counted += v;
  EXPECT_EQ(uint64_t(counted), snap->image_samples);
  EXPECT_EQ(uint64_t(rays_counted) + 24 * 18, snap->primary_rays);  // the analysis's rays apart
  ASSERT_TRUE(snap->sample_positions && snap->sample_lens_counts);
  EXPECT_EQ(snap->sample_positions->size(), snap->image_samples);
  uint64_t lens_total = 0;
  for (uint32_t n : *snap->sample_lens_counts) lens_total += n;
  // The lens samples and the analysis's rays through its 24 x 18 cells (the depth map drawn).
  EXPECT_EQ(lens_total + 24 * 18, snap->primary_rays);
  // The viewer's passes are the command line's: the same image.
  fdof::FourierParams fp = r.fourier;
  fp.bounces = 0;
  fp.analysis.threads = r.params.threads;
  const fdof::RenderResult ref = fdof::render_fourier(*f.context, r.camera, fp);
  EXPECT_EQ(ref.beauty.pixels, snap->result.beauty.pixels);
}

// A drag restarts the render faster than its first pass: each generation that has shown no
// image yet finishes its first pass (then stops), so images keep coming while the drag goes
// on. Before, every restart cancelled the pass in flight and nothing new showed until the
// drag paused. The grace is long here so that the test does not depend on the machine's speed.
TEST(RenderSession, RestartsFasterThanAFirstPassStillShowImages) {
  CornellFixture f;
  RenderSession session(*f.context, 60.0);
  RenderRequest r = f.request(1, 1.0f);
  r.method = fdof::Method::fourier;
  r.params.bounces = 0;
  uint64_t g = 0;
  int shown_during_drag = 0;
  uint64_t newest_shown = 0;
  // A restart every millisecond, for 200 of them and until an image came (at most 60 s: a
  // loaded machine's first pass may take longer than the 200).
  const auto t0 = std::chrono::steady_clock::now();
  float focus = 0.5f;
  for (int i = 0; i < 200 || (shown_during_drag == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)); ++i) {
    focus = 0.5f + 0.005f * float(i % 400);
    r.camera = f.request(1, focus).camera;
    r.metadata.focus_distance = focus;
    g = session.restart(r);
    if (auto snap = session.take_snapshot()) {
      EXPECT_GT(snap->generation, newest_shown) << "never an older image after a newer one";
      newest_shown = snap->generation;
      ++shown_during_drag;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_GE(shown_during_drag, 1);
  // The drag ends: the last request renders on to its end.
  auto last = wait_for(session, [&](const Snapshot& s) { return s.generation == g && s.finished; }, 60);
  ASSERT_TRUE(last);
  EXPECT_FLOAT_EQ(last->metadata.focus_distance, focus);
  EXPECT_EQ(session.error(), "");
}

TEST(RenderSession, SwitchingMethodsRestartsCleanly) {
  CornellFixture f;
  RenderSession session(*f.context);
  RenderRequest fourier = f.request(1, 1.0f);
  fourier.method = fdof::Method::fourier;
  fourier.fourier.analysis.target_error = 0.01f;  // long: it is cancelled
  session.restart(fourier);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const uint64_t g = session.restart(f.request(2, 1.5f));
  auto snap = wait_for(session, [&](const Snapshot& s) { return s.generation == g && s.finished; }, 60);
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->method, fdof::Method::stratified);
  EXPECT_FALSE(snap->maps);
  EXPECT_EQ(snap->spp, 2);
  EXPECT_EQ(session.error(), "");
}

#include "app/viewer/settings.h"

TEST(Settings, RoundTripAndBadValuesAreSkipped) {
  ViewerControls c;
  c.method = fdof::Method::stratified;
  c.target_error = 0.2f;
  c.bounces = 3;
  c.max_spp = 77;
  c.view = find_view("density");
  c.exposure_ev = -1.5f;
  c.tonemap = true;
  c.sample_overlay = true;
  c.max_image_spp = 8.0f;
  c.max_lens_spp = 64;
  c.refinement = false;
  ViewerControls d;
  parse_settings(format_settings(c), d);
  EXPECT_EQ(d.method, fdof::Method::stratified);
  EXPECT_FLOAT_EQ(d.target_error, 0.2f);
  EXPECT_EQ(d.bounces, 3);
  EXPECT_EQ(d.max_spp, 77);
  EXPECT_EQ(d.view, find_view("density"));
  EXPECT_FLOAT_EQ(d.exposure_ev, -1.5f);
  EXPECT_TRUE(d.tonemap);
  EXPECT_TRUE(d.sample_overlay);
  EXPECT_FLOAT_EQ(d.max_image_spp, 8.0f);
  EXPECT_EQ(d.max_lens_spp, 64);
  EXPECT_FALSE(d.refinement);
  // Another version's file: unknown keys, out-of-range and non-numeric values change nothing.
  ViewerControls e;
  parse_settings("method magic\nview normals\ntarget-error 0\nbounces 99\nmax-spp many\nexposure nan\nzoom 3\n", e);
  // Recent scenes keep their spaces and their order.
  ViewerControls f;
  remember_recent(f, "/a/x.gltf");
  remember_recent(f, "/b b/y.glb");
  remember_recent(f, "/a/x.gltf");
  ViewerControls g;
  parse_settings(format_settings(f), g);
  ASSERT_EQ(g.recent.size(), 2u);
  EXPECT_EQ(g.recent[0], "/a/x.gltf");
  EXPECT_EQ(g.recent[1], "/b b/y.glb");
  const ViewerControls defaults;
  EXPECT_EQ(e.method, defaults.method);
  EXPECT_EQ(e.view, defaults.view);
  EXPECT_FLOAT_EQ(e.target_error, defaults.target_error);
  EXPECT_EQ(e.bounces, defaults.bounces);
  EXPECT_EQ(e.max_spp, defaults.max_spp);
  EXPECT_FLOAT_EQ(e.exposure_ev, defaults.exposure_ev);
  // A view of the difference to a reference is not restored: the reference is not saved.
  for (const char* view : {"difference", "relerror"}) {
    ViewerControls r;
    r.view = find_view(view);
    ViewerControls restored;
    parse_settings(format_settings(r), restored);
    EXPECT_EQ(restored.view, defaults.view) << view;
  }
}

TEST(Settings, SavedUnderXdgConfigHomeAndLoadedBack) {
  const std::string dir = ::testing::TempDir() + "/fdof_settings_" + std::to_string(::getpid());
  setenv("XDG_CONFIG_HOME", dir.c_str(), 1);
  EXPECT_EQ(settings_path(), dir + "/fdof/viewer.conf");
  ViewerControls c;
  c.target_error = 0.3f;
  c.view = find_view("lens");
  EXPECT_EQ(save_settings(c), "");
  ViewerControls d;
  load_settings(d);
  EXPECT_FLOAT_EQ(d.target_error, 0.3f);
  EXPECT_EQ(d.view, find_view("lens"));
  std::filesystem::remove_all(dir);
  unsetenv("XDG_CONFIG_HOME");
}

#include "app/viewer/reference.h"
#include "core/exr_io.h"
#include "core/render_output.h"

TEST(Reference, ErrorsMatchTheRelMseFormula) {
  fdof::Image ref(2, 1, 3), beauty(2, 1, 4, 1.0f);
  ref.pixels = {1, 1, 1, 0, 0, 0};
  beauty.pixels = {2, 1, 1, 1, 0, 0, 0, 1};  // pixel 0: R off by 1; pixel 1: exact
  const ReferenceErrors e = compare_to_reference(beauty, ref);
  // (1^2 / (1 + 0.01)) over 6 channel values.
  EXPECT_NEAR(e.relmse, (1.0 / 1.01) / 6.0, 1e-9);
  EXPECT_NEAR(e.relative.image.at(0, 0, 0), (1.0 / 1.01) / 3.0, 1e-6);
  EXPECT_FLOAT_EQ(e.relative.image.at(1, 0, 0), 0.0f);
  EXPECT_NEAR(e.difference.image.at(0, 0, 0), 0.2126f, 1e-6);
  ErrorHistory h;
  h.add(1, 0.1, 0.5);
  h.add(1, 0.2, 0.25);
  h.add(2, 0.05, 0.9);  // a new generation starts a new curve
  ASSERT_EQ(h.error.size(), 1u);
  EXPECT_FLOAT_EQ(h.error[0], 0.9f);
}

// A reference made with another lens measures the change of lens, not the render: the status
// says so, from the reference's header (written by fdof render and the viewer's export).
TEST(Reference, AReferenceOfAnotherLensIsNamedAsSuch) {
  const std::string dir = ::testing::TempDir() + "/fdof_reference_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/ref.exr";
  fdof::RenderResult made;
  made.beauty = fdof::Image(4, 3, 4, 0.5f);
  made.depth = fdof::Image(4, 3, 1, 1.0f);
  made.normal = fdof::Image(4, 3, 3, 0.0f);
  made.albedo = fdof::Image(4, 3, 3, 0.5f);
  fdof::RenderMetadata meta;
  meta.focus_distance = 2.473f;
  meta.aperture_diameter = 0.035f;
  meta.bounces = 1;
  fdof::write_exr(path, fdof::make_render_exr(made, meta, {}));
  ReferenceSettings settings;
  const fdof::Image rgb = read_reference(path, 4, 3, &settings);
  EXPECT_EQ(rgb.channels, 3);
  EXPECT_FLOAT_EQ(settings.focus_distance, 2.473f);
  EXPECT_FLOAT_EQ(settings.aperture_diameter, 0.035f);
  EXPECT_EQ(settings.bounces, 1);
  EXPECT_EQ(reference_mismatch(settings, meta), "");
  fdof::RenderMetadata moved = meta;
  moved.focus_distance = 0.6f;
  EXPECT_NE(reference_mismatch(settings, moved).find("focus 2.473 m"), std::string::npos) << reference_mismatch(settings, moved);
  moved = meta;
  moved.aperture_diameter = 0.0f;  // a pinhole against a lens
  EXPECT_NE(reference_mismatch(settings, moved).find("aperture 35 mm"), std::string::npos);
  moved.bounces = 0;
  EXPECT_NE(reference_mismatch(settings, moved).find("1 bounce:"), std::string::npos) << reference_mismatch(settings, moved);
  // Two pinholes: the focus does not matter.
  ReferenceSettings pinhole = settings;
  pinhole.aperture_diameter = 0.0f;
  moved = meta;
  moved.aperture_diameter = 0.0f;
  moved.focus_distance = 0.6f;
  EXPECT_EQ(reference_mismatch(pinhole, moved), "");
  // A bladed aperture against a disk, and blades turned.
  moved = meta;
  moved.blades = 6;
  EXPECT_NE(reference_mismatch(settings, moved).find("a round aperture"), std::string::npos);
  ReferenceSettings bladed = settings;
  bladed.blades = 6;
  bladed.blade_rotation = 30.0f;
  EXPECT_NE(reference_mismatch(bladed, moved).find("blades turned 30 deg"), std::string::npos);
  moved.blade_rotation = 30.0f;
  EXPECT_EQ(reference_mismatch(bladed, moved), "");
  // Within rounding of the header's float: the same lens.
  moved = meta;
  moved.focus_distance = 2.473f * (1.0f + 1e-5f);
  EXPECT_EQ(reference_mismatch(settings, moved), "");
  // A reference whose header says nothing of its lens (another program's EXR): nothing to say.
  EXPECT_EQ(reference_mismatch(ReferenceSettings(), moved), "");
  std::filesystem::remove_all(dir);
}

// 1,000 random, rapid parameter changes while rendering, both methods mixed: no crash, no
// deadlock, and the last request is what is rendered in the end.
TEST(RenderSession, ThousandRandomChangesEndOnTheLastRequest) {
  CornellFixture f;
  RenderSession session(*f.context);
  fdof::Rng rng(2026, 1);
  uint64_t g = 0;
  RenderRequest last;
  for (int i = 0; i < 1000; ++i) {
    RenderRequest r = f.request(1 + int(rng.next_u32() % 64), 0.2f + 3.0f * rng.next_float());
    r.camera.aperture_radius = rng.next_float() < 0.2f ? 0.0f : 0.05f * rng.next_float();
    r.camera.blades = rng.next_float() < 0.5f ? 0 : 3 + int(rng.next_u32() % 6);
    r.params.bounces = int(rng.next_u32() % 2);
    r.method = rng.next_float() < 0.5f ? fdof::Method::fourier : fdof::Method::stratified;
    r.fourier.analysis.target_error = 0.1f + 0.7f * rng.next_float();
    g = session.restart(r);
    last = r;
    if (i % 3 == 0) session.take_snapshot();
    if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  auto snap = wait_for(session, [&](const Snapshot& s) { return s.generation == g && s.passes >= 1; }, 120);
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->method, last.method);
  EXPECT_FLOAT_EQ(snap->metadata.focus_distance, last.metadata.focus_distance);
  EXPECT_EQ(session.error(), "");
  for (float v : snap->result.beauty.pixels) ASSERT_TRUE(std::isfinite(v));
}
