#include "app/viewer/render_session.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <utility>

#include "app/viewer/views.h"
#include "core/false_color.h"

namespace fdof::view {

int next_pass_samples(int samples_done, int max_spp) {
  return std::max(0, std::min(std::max(samples_done, 1), max_spp - samples_done));
}

std::pair<float, float> depth_range(const Image& depth) {
  float lo = kMissDepth, hi = 0.0f;
  for (float z : depth.pixels)
    if (z < kMissDepth) {
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
  if (lo >= kMissDepth) return {0.0f, 0.0f};
  return {lo, hi};
}

void lower_thread_priority() {
  // On Linux the nice value is per thread (the tid is a PRIO_PROCESS id).
  setpriority(PRIO_PROCESS, id_t(syscall(SYS_gettid)), 10);
}

RenderSession::RenderSession(const SceneContext& context, double first_image_grace_seconds)
    : context_(context), first_image_grace_seconds_(first_image_grace_seconds), worker_([this] { run(); }) {}

RenderSession::~RenderSession() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    cancel_ = true;
  }
  wake_.notify_all();
  worker_.join();
}

uint64_t RenderSession::restart(const RenderRequest& request) {
  uint64_t g;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = request;
    max_spp_ = request.params.spp;
    g = ++generation_;
    superseded_ = true;
    const double running =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    // A method switch throws the pass in flight away whatever it is.
    if (!busy_ || first_published_ || running > first_image_grace_seconds_ || request.method != running_method_) cancel_ = true;
    error_.clear();
  }
  wake_.notify_all();
  return g;
}

void RenderSession::set_max_spp(int max_spp) {
  {
    // Stored under the mutex so an idle worker cannot miss the wake-up.
    std::lock_guard<std::mutex> lock(mutex_);
    max_spp_ = std::max(1, max_spp);
  }
  wake_.notify_all();
}

std::optional<Snapshot> RenderSession::take_snapshot() {
  std::lock_guard<std::mutex> lock(mutex_);
  // The grace ends here too: with no further restart, a spared first pass that runs past it is
  // cancelled (the UI takes snapshots every frame), and the newest request starts.
  if (busy_ && superseded_ && !first_published_ &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count() > first_image_grace_seconds_)
    cancel_ = true;
  std::optional<Snapshot> out = std::move(slot_);
  slot_.reset();
  return out;
}

bool RenderSession::has_snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return slot_.has_value();
}

std::string RenderSession::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void RenderSession::run() {
  lower_thread_priority();
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || pending_.has_value(); });
    if (stop_) return;
    const RenderRequest request = std::move(*pending_);
    pending_.reset();
    const uint64_t generation = generation_.load();
    // Cleared under the mutex: a restart() after this point sets them again and is seen.
    cancel_ = false;
    superseded_ = false;
    busy_ = true;
    first_published_ = false;
    started_ = std::chrono::steady_clock::now();
    running_method_ = request.method;
    lock.unlock();
    render_generation(request, generation);
    lock.lock();
    busy_ = false;
  }
}

namespace {

}  // namespace

MapLayer make_layer(Image image, bool log_scale) {
  // The colour range of fdof analyze's PNGs: the 1st to 99th percentile (of the positive values
  // on a log scale), so that a few extreme pixels do not squeeze the rest of the map into one
  // colour, with the note of a constant map's value or of data past the range.
  const FalseColorScale scale = auto_scale(image, log_scale, "", "");
  MapLayer l;
  l.min = scale.lo;
  l.max = scale.hi;
  l.note = scale.note;
  l.image = std::move(image);
  return l;
}

std::map<std::string, MapLayer> make_map_layers(const AnalysisMaps& maps, const Image& samples_per_pixel, const Image& rays_per_pixel) {
  std::map<std::string, MapLayer> out;
  // Each on the scale of the view that shows it.
  for (const auto& [name, image] : std::initializer_list<std::pair<const char*, const Image*>>{
           {"coc", &maps.coc}, {"bandwidth", &maps.bandwidth}, {"density", &maps.density}, {"lens_spp", &maps.lens_spp},
           {"lens_variance", &maps.lens_variance}, {"occlusion", &maps.occlusion}, {"samples", &samples_per_pixel},
           {"rays", &rays_per_pixel}})
    out[name] = make_layer(*image, layer_log_scale(name));
  return out;
}

std::vector<ExtraLayer> Snapshot::extra_layers() const {
  std::vector<ExtraLayer> out;
  if (!maps) return out;
  for (const auto& [name, exr_name] : std::vector<std::pair<std::string, std::string>>{
           {"coc", "coc.Y"}, {"bandwidth", "bandwidth.Y"}, {"density", "density.Y"}, {"lens_variance", "lens_variance.Y"},
           {"lens_spp", "lens_spp.Y"}, {"occlusion", "occlusion.Y"}, {"samples", "samples.Y"},
           {"rays", "rays.Y"}}) {
    const auto it = maps->find(name);
    if (it != maps->end()) out.push_back({exr_name, it->second.image});
  }
  return out;
}

void RenderSession::render_fourier_generation(const RenderRequest& request, uint64_t generation) {
  FourierParams fp = request.fourier;
  fp.analysis.seed = request.params.seed;
  fp.analysis.threads = request.params.threads;
  fp.bounces = request.params.bounces;
  fp.stop_at_target = true;
  FourierRender render(context_, request.camera, fp, &analysis_cache_);
  if (cancel_) return;
  const auto [zmin, zmax] = depth_range(render.maps().depth);
  int passes = 0;
  while (!render.finished()) {
    if (!render.run_pass(&cancel_)) return;
    ++passes;
    Snapshot s;
    s.generation = generation;
    s.result = render.take_result();
    s.metadata = request.metadata;
    s.metadata.target_error = render.passes().back().target_error;
    s.method = Method::fourier;
    s.passes = passes;
    s.primary_rays = s.result.stats.rays.camera;
    s.image_samples = s.result.stats.image_samples;
    s.seconds = s.result.stats.total_seconds;
    s.target_error = render.passes().back().target_error;
    s.depth_min = zmin;
    s.depth_max = zmax;
    auto layers = make_map_layers(render.maps(), render.samples_per_pixel(), render.rays_per_pixel());
    s.maps = std::make_shared<const std::map<std::string, MapLayer>>(std::move(layers));
    s.sample_positions = std::make_shared<const std::vector<glm::vec2>>(render.sample_positions());
    s.sample_lens_counts = std::make_shared<const std::vector<uint32_t>>(render.sample_lens_counts());
    s.finished = render.finished();
    publish(std::move(s));
    if (cancel_ || superseded_) return;
  }
  // Done: run() idles until a restart or a stop.
}

void RenderSession::render_generation(const RenderRequest& request, uint64_t generation) {
  try {
    if (request.method == Method::fourier) {
      render_fourier_generation(request, generation);
      return;
    }
    StratifiedRender render(context_, request.camera, request.params);
    const auto [zmin, zmax] = depth_range(render.result().depth);
    int passes = 0;
    for (;;) {
      const int count = next_pass_samples(render.samples_done(), max_spp_.load());
      if (count == 0) {
        // Budget spent: idle until a restart, a stop or a larger budget.
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || pending_.has_value() || max_spp_.load() > render.samples_done(); });
        if (stop_ || pending_) return;
        continue;
      }
      if (!render.add_samples(count, &cancel_)) return;
      ++passes;
      Snapshot s;
      s.generation = generation;
      s.result = render.result();
      s.metadata = request.metadata;
      s.passes = passes;
      s.spp = render.samples_done();
      s.primary_rays = s.result.stats.rays.camera;
      s.seconds = s.result.stats.total_seconds;
      s.finished = s.spp >= max_spp_.load();
      s.depth_min = zmin;
      s.depth_max = zmax;
      s.image_samples = s.result.stats.image_samples;
      publish(std::move(s));
      if (cancel_ || superseded_) return;
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (generation == generation_.load()) error_ = e.what();  // not a superseded one's
  }
}

void RenderSession::publish(Snapshot&& snapshot) {
  std::lock_guard<std::mutex> lock(mutex_);
  first_published_ = true;
  // A restart came in meanwhile: only the first image of the worker's generation still goes
  // out (the grace above), never in place of a newer one.
  if (snapshot.generation != generation_.load() && (snapshot.passes != 1 || (slot_ && slot_->generation > snapshot.generation)))
    return;
  slot_ = std::move(snapshot);
}

}  // namespace fdof::view
