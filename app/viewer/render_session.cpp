#include "app/viewer/render_session.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>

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

RenderSession::RenderSession(const SceneContext& context) : context_(context), worker_([this] { run(); }) {}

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
    cancel_ = true;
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
    // Cleared under the mutex: a restart() after this point sets it again and is seen.
    cancel_ = false;
    lock.unlock();
    render_generation(request, generation);
    lock.lock();
  }
}

void RenderSession::render_generation(const RenderRequest& request, uint64_t generation) {
  try {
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
      publish(std::move(s));
      if (cancel_) return;
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = e.what();
  }
}

void RenderSession::publish(Snapshot&& snapshot) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (snapshot.generation != generation_.load()) return;  // a restart came in meanwhile
  slot_ = std::move(snapshot);
}

}  // namespace fdof::view
