// Progressive rendering on a worker thread for the viewer. No GL here: the worker only fills
// snapshots; the UI thread polls them and uploads what is current.
//
// Generations: every restart() gets a new number and sets the cancel flag; the worker drops
// the pass in flight (StratifiedRender checks the flag per 16x16 tile) and starts the newest
// request. The UI never waits for the worker: restart() only swaps a request under a mutex.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <map>
#include <memory>

#include "core/adaptive.h"
#include "core/method.h"
#include "core/render.h"
#include "core/render_output.h"

namespace fdof::view {

// One render the UI asks for. Stratified: params.spp is the sample budget (max spp). Fourier:
// the analysis, then the adaptive passes down to fourier.analysis.target_error.
struct RenderRequest {
  Camera camera;
  RenderParams params;
  Method method = Method::stratified;
  FourierParams fourier;    // method fourier (seed, threads and bounces come from params)
  RenderMetadata metadata;  // what an EXR export of this render records
};

// A single-channel map the viewer can show, with the range of its finite values.
struct MapLayer {
  Image image;
  float min = 0.0f, max = 0.0f;  // the colour range (see make_layer)
  std::string note;              // what the colours cannot say: a constant value, clipped data
};

// What the worker publishes after each progressive pass.
struct Snapshot {
  uint64_t generation = 0;
  RenderResult result;  // beauty RGBA, depth, normal, albedo, stats
  RenderMetadata metadata;
  int passes = 0;       // progressive passes done in this generation
  int spp = 0;          // samples per pixel so far
  uint64_t primary_rays = 0;
  double seconds = 0.0;  // render time so far (depth map and passes; idle time excluded)
  bool finished = false; // the budget at publish time is spent (set_max_spp may raise it)
  float depth_min = 0.0f, depth_max = 0.0f;  // metres over pixels that hit geometry; 0, 0 = none
  Method method = Method::stratified;
  uint64_t image_samples = 0;
  float target_error = 0.0f;  // fourier: the last pass's E
  // Fourier: the analysis maps, samples.Y and rays.Y by layer name ("coc", "bandwidth",
  // "density", "lens_spp", "occlusion", "samples", "rays"), shared between snapshots of one
  // generation.
  std::shared_ptr<const std::map<std::string, MapLayer>> maps;
  // Fourier: the image samples (pixels) and their lens counts, for the overlay.
  std::shared_ptr<const std::vector<glm::vec2>> sample_positions;
  std::shared_ptr<const std::vector<uint32_t>> sample_lens_counts;
  // The layers an EXR export adds to make_render_exr's (the same file `fdof render` writes).
  std::vector<ExtraLayer> extra_layers() const;
};

// A map as a viewer layer: its colour range is the 1st to 99th percentile of its positive values.
MapLayer make_layer(Image image, bool log_scale);

// The fourier render's maps as viewer layers, with their ranges (positive values for log views).
std::map<std::string, MapLayer> make_map_layers(const AnalysisMaps& maps, const Image& samples_per_pixel, const Image& rays_per_pixel);

// Samples the next progressive pass adds: 1, 1, 2, 4, 8, ... (each pass doubles the total),
// capped so the total never exceeds max_spp; 0 once it is reached.
int next_pass_samples(int samples_done, int max_spp);

// Nearest and farthest depth (metres) of pixels that hit geometry; {0, 0} if none do.
std::pair<float, float> depth_range(const Image& depth);

// Lowers the calling thread's scheduling priority (Linux nice +10) so that render work never
// takes the CPU from the UI thread. Threads inherit it, so call it before spawning TBB work.
void lower_thread_priority();

class RenderSession {
 public:
  // The context must outlive the session. A restart lets a generation of the same method that
  // has not yet published its first image, and began less than `first_image_grace_seconds`
  // ago, finish that first pass (then it stops; take_snapshot cancels it once the grace is
  // over): while a slider is dragged, restarts come faster than a first pass, and cancelling
  // each one left the old image on screen until the drag paused.
  explicit RenderSession(const SceneContext& context, double first_image_grace_seconds = 0.5);
  // Cancels the pass in flight and joins the worker (at most one tile of work per thread).
  ~RenderSession();
  RenderSession(const RenderSession&) = delete;
  RenderSession& operator=(const RenderSession&) = delete;

  // Starts a new generation rendering `request` and returns its number. Never blocks on a pass.
  uint64_t restart(const RenderRequest& request);
  // Changes the sample budget of the current generation without restarting it: a finished
  // render resumes when the budget grows.
  void set_max_spp(int max_spp);
  // The generation of the latest restart() (0 before the first).
  uint64_t generation() const { return generation_.load(); }
  // Moves out the newest published snapshot, if any since the last call. It may belong to an
  // older generation (a first image finished after a restart): the caller compares with
  // generation() and with what it shows.
  std::optional<Snapshot> take_snapshot();
  // True if a snapshot waits to be taken (cheap: for deciding whether to draw a frame).
  bool has_snapshot() const;
  // The last error a render threw ("" if none).
  std::string error() const;

 private:
  void run();
  void render_generation(const RenderRequest& request, uint64_t generation);
  void render_fourier_generation(const RenderRequest& request, uint64_t generation);
  void publish(Snapshot&& snapshot);

  const SceneContext& context_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<RenderRequest> pending_;
  std::optional<Snapshot> slot_;
  std::string error_;
  bool stop_ = false;
  std::atomic<uint64_t> generation_{0};
  std::atomic<bool> cancel_{false};      // stop now, mid-pass
  std::atomic<bool> superseded_{false};  // a newer request waits: stop after the pass
  // The worker's generation: under mutex_.
  bool busy_ = false;
  bool first_published_ = false;
  std::chrono::steady_clock::time_point started_;
  Method running_method_ = Method::stratified;
  const double first_image_grace_seconds_;
  std::atomic<int> max_spp_{1};
  // The analysis' texture pyramids and scratch memory, kept for the scene's life so that a
  // focus or aperture change does not rebuild them. Only the worker touches it.
  AnalysisCache analysis_cache_;
  std::thread worker_;
};

}  // namespace fdof::view
