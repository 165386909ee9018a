#include "core/adaptive.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/sample_placement.h"
#include "core/material.h"
#include "core/sampling.h"
#include "core/threads.h"

namespace fdof {
namespace {

// Runs `f` in an arena of `threads` threads (0 = all), so that the placement and the
// reconstruction, whose parallel loops take no thread count of their own, honour --threads.
template <class F>
auto with_threads(int threads, F&& f) {
  tbb::task_arena arena(arena_concurrency(threads));
  return arena.execute(std::forward<F>(f));
}

// Per pixel, the sum of `weight(s)` over the samples whose position lies in it.
template <class Samples, class Weight>
Image sum_over_pixels(const Samples& samples, int width, int height, Weight weight) {
  Image out(width, height, 1, 0.0f);
  for (const auto& s : samples) {
    const int px = std::clamp(int(s.film.x), 0, width - 1), py = std::clamp(int(s.film.y), 0, height - 1);
    out.at(px, py, 0) += weight(s);
  }
  return out;
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Camera samples per task: enough to amortise scheduling, few enough to balance two cores.
constexpr uint64_t kRaysPerTask = 2048;
// Progressive passes per halving of the target error.
constexpr float kPassesPerHalving = 2.0f;
// Pixels per side of the cells the measured variance is pooled in.
constexpr int kNoiseCell = 8;
// Lens samples every image sample of the first pass gets at least: two measure a variance.
constexpr uint32_t kPilotLensSamples = 2;
// Pooled degrees of freedom from which a measured variance caps the analysis' prediction, and
// the margin it is allowed above the measurement.
constexpr float kTrustedDegreesOfFreedom = 16.0f;
constexpr float kMeasuredVarianceMargin = 4.0f;

float clamp_error(float e) { return std::isfinite(e) ? std::clamp(e, kMinTargetError, kMaxTargetError) : kMaxTargetError; }

// N_l as a count's upper clamp.
double lens_count_cap(int max_lens_spp) { return double(std::clamp(max_lens_spp, 1, 1 << 24)); }

// The factor on the analysis' density at target error E.
float density_scale_at(float target_error) {
  const float s = kDensityReferenceError / clamp_error(target_error);
  return std::isfinite(s) ? std::clamp(s, 1e-9f, 1e9f) : 1e9f;
}

}  // namespace

float lens_samples_for(float variance, float target_error, int max_lens_spp, bool has_lens) {
  if (!has_lens) return 1.0f;
  const float n_max = float(lens_count_cap(max_lens_spp));
  const float k = std::pow(clamp_error(target_error), -4.0f / 3.0f);
  const float n = k * std::pow(std::max(variance, 0.0f), 1.0f / 1.5f);
  return std::isfinite(n) ? std::clamp(n, 1.0f, n_max) : n_max;
}

float noise_samples_unclamped(float variance, float target_error) {
  const float e = clamp_error(target_error);
  const float n = std::max(variance, 0.0f) / (e * e);
  return std::isfinite(n) ? std::min(n, 1e30f) : 1e30f;
}

float noise_samples_for(float variance, float target_error, int max_lens_spp) {
  return std::clamp(noise_samples_unclamped(variance, target_error), 1.0f, float(lens_count_cap(max_lens_spp)));
}

double neyman_noise_scale(std::span<const LensAsk> asks, int max_lens_spp) {
  const double n_max = lens_count_cap(max_lens_spp);
  // Per sample with noise: sqrt(n / rho), n / rho (its error's weight) and 1 / clamp(n), the
  // equal-error count's inverse.
  struct Term {
    double root, weight, equal_inverse;
  };
  std::vector<Term> terms;
  terms.reserve(asks.size());
  // The scale without the clamps, from the samples the equal-error counts leave under N_l (a
  // sample at it, a non-finite variance for one, would set it alone): a first guess.
  double roots = 0.0, equal_error = 0.0;
  for (const LensAsk& a : asks) {
    const double n = double(a.noise_count), rho = double(a.density);
    if (!(n > 0.0)) continue;
    const Term t{std::min(std::sqrt(n / rho), 1e15), n / rho, 1.0 / std::clamp(n, 1.0, n_max)};
    terms.push_back(t);
    if (n < n_max) {
      roots += t.root;
      equal_error += t.weight * t.equal_inverse;
    }
  }
  if (terms.empty()) return 0.0;
  const double guess = roots > 0.0 && equal_error > 0.0 ? roots / equal_error : 1.0;
  // The summed error n / (rho m) of the counts at a scale, less the equal-error counts': summed
  // as differences, so that a sample at N_l either way (a non-finite variance reads n = 1e30)
  // adds exactly nothing rather than swamping the rest. Fixed chunks, summed in order: the scale,
  // and every count, does not depend on the thread count.
  constexpr size_t kChunk = 8192;
  std::vector<double> partial((terms.size() + kChunk - 1) / kChunk);
  const auto excess_error = [&](double scale) {
    tbb::parallel_for(size_t(0), partial.size(), [&](size_t k) {
      double excess = 0.0;
      for (size_t i = k * kChunk, end = std::min(terms.size(), i + kChunk); i < end; ++i) {
        const Term& t = terms[i];
        excess += t.weight * (1.0 / std::clamp(scale * t.root, 1.0, n_max) - t.equal_inverse);
      }
      partial[k] = excess;
    });
    double excess = 0.0;
    for (double e : partial) excess += e;
    return excess;
  };
  // The excess falls as the scale grows: from the guess, steps of 4 octaves out to the first
  // that changes its sign, then 14 halvings of that step (to 0.017%).
  double lo = std::log2(guess), hi = lo;
  const double at_guess = excess_error(std::exp2(lo));
  if (at_guess > 0.0) {
    for (int step = 0; step < 64; ++step) {
      lo = hi;
      hi += 4.0;
      if (!(excess_error(std::exp2(hi)) > 0.0)) break;
    }
  } else if (at_guess < 0.0) {
    for (int step = 0; step < 64; ++step) {
      hi = lo;
      lo -= 4.0;
      if (!(excess_error(std::exp2(lo)) < 0.0)) break;
    }
  }
  for (int step = 0; step < 14; ++step) {
    const double mid = 0.5 * (lo + hi);
    (excess_error(std::exp2(mid)) > 0.0 ? lo : hi) = mid;
  }
  return std::exp2(hi);
}

float allocated_noise_samples(const LensAsk& ask, double neyman_scale, int max_lens_spp) {
  const double n_max = lens_count_cap(max_lens_spp);
  const double n = neyman_scale > 0.0 ? neyman_scale * std::sqrt(double(ask.noise_count) / double(ask.density))
                                      : double(ask.noise_count);
  return float(std::isfinite(n) ? std::clamp(n, 1.0, n_max) : n_max);
}

FourierRender::FourierRender(const SceneContext& context, const Camera& camera, const FourierParams& params,
                             AnalysisCache* cache)
    : context_(context), camera_(camera), params_(params) {
  stats_.method = "fourier";
  params_.analysis.target_error = clamp_error(params_.analysis.target_error);
  params_.first_pass_error = std::max(clamp_error(params_.first_pass_error), params_.analysis.target_error);
  // Passes from the first pass's error down to the target, E falling by sqrt(2) each time:
  // about 2.5 to 3 times the rays of the pass before, so a time budget is used closely.
  passes_in_schedule_ =
      1 + int(std::ceil(kPassesPerHalving * std::log2(params_.first_pass_error / params_.analysis.target_error) - 1e-3f));
  passes_in_schedule_ = std::clamp(passes_in_schedule_, 1, 128);
  const auto t0 = Clock::now();
  if (cache) {
    maps_ = analyze(context, camera, params_.analysis, *cache);
  } else {
    maps_ = analyze(context, camera, params_.analysis);
  }
  stats_.add_stage("analysis", seconds_since(t0));
  stats_.analysis_stages = maps_.stages;
  stats_.total_seconds = seconds_since(t0);
  // The analysis's rays are the render's too, as the other methods count their depth maps: its
  // camera rays (every pixel's, or only the cells' where the depth map was drawn) and its
  // shadow rays. Before, an equal-ray comparison left them out in fourier's favour.
  stats_.rays.camera += maps_.depth_rays;
  stats_.rays.shadow += maps_.analysis_rays - maps_.depth_rays;
}

float FourierRender::error_of_pass(int pass) const {
  if (pass == fitted_pass_) return fitted_error_;
  return params_.analysis.target_error * std::exp2(float(passes_in_schedule_ - 1 - pass) / kPassesPerHalving);
}

float FourierRender::density_scale(float target_error) const { return density_scale_at(target_error); }

LensAsk FourierRender::lens_ask(const ImageSample& s, float target_error, const Image& density) const {
  const int px = std::clamp(int(s.film.x), 0, maps_.width - 1), py = std::clamp(int(s.film.y), 0, maps_.height - 1);
  // E is the pixel's error: a pixel averaging rho > 1 image samples lets each carry rho times
  // the variance (Eq. 6 with sigma^2 / rho).
  // Where enough lens samples have been measured, the prediction is capped by a few times the
  // measured variance: the analysis bounds the lens variance from the spectra and can be far
  // above it (dark, glossy, finely textured surfaces), and each of its excess rays is wasted.
  float predicted = maps_.lens_variance.at(px, py, 0);
  const glm::vec3 measured = measured_at(s.film);  // (variance, degrees of freedom, nets' variance)
  if (measured.y >= kTrustedDegreesOfFreedom) predicted = std::min(predicted, kMeasuredVarianceMargin * measured.x);
  const float per_sample_variance = predicted / std::max(1.0f, density.at(px, py, 0));
  const float n_lens = lens_samples_for(per_sample_variance, target_error, params_.analysis.max_lens_spp,
                                        camera_.aperture_radius > 0.0f);
  // The reconstruction averages the noise of about K/3 samples (a Gaussian over K), or of the
  // rho samples in the pixel where there are more.
  const float averaged = std::max(density.at(px, py, 0), float(params_.reconstruction.neighbours) / 3.0f);
  // The noise term from the nets' variance: the error of the sample's stratified estimate, which
  // is below the variance of one path's where the lens samples' strata resolve the variation.
  LensAsk ask;
  ask.analysis_count = n_lens;
  ask.noise_count = noise_samples_unclamped(measured.z / std::max(1.0f, averaged), target_error);
  // Where the samples showed a jump the density blurs (a refinement floor), the error left is
  // the reconstruction's: the noise term asks there for a fraction f of its samples, the rays
  // going to the next passes. Neyman's counts go as sqrt(n), so n takes f^2; the pass's scale
  // then holds the image's error with that noise counted at f^2 of its weight, so that where
  // jumps are many every sample asks for fewer (docs/adaptive.md: f on the count alone, with the
  // error held as it is, read 7-15% worse on cubes and 10-11% on the default scene at 2M rays).
  if (refinement_floor_at(refinement_floor_, params_.refinement.cell_px, px, py) > 0.0f) {
    const float fraction = std::clamp(params_.refinement.noise_samples_fraction, 1e-6f, 1.0f);
    ask.noise_count *= params_.neyman_noise_samples ? fraction * fraction : fraction;
  }
  const float rho = density.at(px, py, 0);
  ask.density = rho > 1e-6f ? rho : 1e-6f;  // NaN too
  return ask;
}

uint32_t FourierRender::lens_count(const ImageSample& s, const LensAsk& ask, double neyman_scale) const {
  const float n = std::max(ask.analysis_count, allocated_noise_samples(ask, neyman_scale, params_.analysis.max_lens_spp));
  // Rounded up with probability equal to the fraction: the expected count is n, and a smaller
  // error never gives fewer samples.
  const uint32_t floor_count = passes_.empty() ? std::min<uint32_t>(kPilotLensSamples, uint32_t(std::max(1, params_.analysis.max_lens_spp))) : 1u;
  return std::max(floor_count, uint32_t(std::floor(n + s.round_u)));
}

FourierRender::ImageSample FourierRender::make_sample(const PlacedSample& p) const {
  ImageSample s;
  s.film = p.film;
  s.id = p.id;
  Rng rng(hash_keys(params_.analysis.seed, p.id, 0x0d0dULL), 0);
  s.round_u = rng.next_float();
  s.film_offset.x = rng.next_float();
  s.film_offset.y = rng.next_float();
  // The lens offset: a (0,2)-sequence over the tile's ranks, so that the image samples of a
  // region, each with few lens samples, cover the lens evenly between them.
  const uint64_t tile_seed = hash_keys(params_.analysis.seed, p.tile, 0x1e25ULL);
  s.lens_offset = glm::vec2(sobol_owen(p.rank, 2, tile_seed), sobol_owen(p.rank, 3, tile_seed));
  return s;
}

const FourierRender::PlanCache& FourierRender::planned() const {
  const int pass = int(passes_.size());
  if (plan_cache_.pass == pass) return plan_cache_;
  const auto t0 = Clock::now();
  PlanCache& c = plan_cache_;
  c.pass = pass;
  c.plan = PassPlan();
  c.plan.target_error = error_of_pass(pass);
  c.plan.density_scale = density_scale(c.plan.target_error);
  std::vector<PlacedSample> placed = with_threads(params_.analysis.threads, [&] {
    if (safe_density_.empty()) safe_density_ = SafeDensity(maps_.density, params_.reconstruction.neighbours);
    c.density = safe_density_.at_scale(c.plan.density_scale);
    apply_refinement_floor(refinement_floor_, params_.refinement.cell_px, c.density);
    return place_image_samples(sampled_density_, c.density, params_.analysis.seed);
  });
  // An image smaller than a tile can draw no sample at a low density: the first pass then
  // takes one at the image centre (an id no tile point has), so that there is an image.
  if (pass == 0 && placed.empty() && maps_.width > 0 && maps_.height > 0)
    placed.push_back({glm::vec2(0.5f * float(maps_.width), 0.5f * float(maps_.height)), ~uint64_t(0), 0u, 0u});
  c.added.assign(placed.size(), ImageSample());
  c.plan.new_image_samples = c.added.size();
  // Every sample's lens count after the pass, old samples then new (each sample's own: the
  // threads do not change it).
  const size_t old_count = samples_.size();
  c.wanted.assign(old_count + placed.size(), 0u);
  std::vector<LensAsk> asks(c.wanted.size());
  const auto sample = [&](size_t i) -> const ImageSample& { return i < old_count ? samples_[i] : c.added[i - old_count]; };
  with_threads(params_.analysis.threads, [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, c.wanted.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        if (i >= old_count) c.added[i - old_count] = make_sample(placed[i - old_count]);
        asks[i] = lens_ask(sample(i), c.plan.target_error, c.density);
      }
    });
    // The noise term's samples shared out over the whole pass (nothing is measured before the
    // first pass).
    const double neyman_scale =
        params_.neyman_noise_samples && !passes_.empty() ? neyman_noise_scale(asks, params_.analysis.max_lens_spp) : 0.0;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, c.wanted.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        c.wanted[i] = lens_count(sample(i), asks[i], neyman_scale);
        if (i < old_count) c.wanted[i] = std::max(c.wanted[i], samples_[i].lens_done);
      }
    });
    return 0;
  });
  uint64_t rays = 0;
  for (size_t i = 0; i < c.wanted.size(); ++i) rays += c.wanted[i] - (i < old_count ? samples_[i].lens_done : 0u);
  c.plan.primary_rays = rays;
  // Billed when made: a plan made to decide whether the next pass fits a budget costs the
  // render its time even where the pass does not run (before, only the pass's own bookkeeping
  // was counted, and plans made by finished() went unbilled).
  const double seconds = seconds_since(t0);
  stats_.add_stage("placement", seconds);
  stats_.total_seconds += seconds;
  return c;
}

PassPlan FourierRender::plan_next_pass() const { return planned().plan; }

bool FourierRender::finished() const {
  const int pass = int(passes_.size());
  if (params_.stop_at_target && pass >= passes_in_schedule_) return true;
  if (pass >= 128) return true;
  if (fitted_pass_ >= 0 && pass > fitted_pass_) return true;  // the budget's last pass is done
  if (fitted_pass_ == -2) return true;
  if (pass == 0) return false;  // the first pass always runs: a budget never leaves no image
  const bool budgeted = params_.time_budget > 0.0 || params_.ray_budget > 0;
  if (!params_.stop_at_target && !budgeted && pass >= passes_in_schedule_) return true;
  const PassPlan plan = plan_next_pass();
  // Every count at its clamp: another pass would add nothing. Within the schedule a pass that
  // adds nothing costs only its placement, and a later one may add: the density grows as E
  // falls, from below the floor of 1/256 per pixel (a flat region at rho_min reaches it only
  // at E = 0.2), so stopping there ended renders at their first pass with a few rays.
  if (plan.primary_rays == 0 && pass >= passes_in_schedule_) return true;
  if (!budgeted) return false;
  if (fits_budget(plan)) return false;
  return !fit_last_pass();
}

bool FourierRender::fits_budget(const PassPlan& plan, double time_share) const {
  if (params_.ray_budget > 0 && stats_.rays.camera + plan.primary_rays > params_.ray_budget) return false;
  if (params_.time_budget > 0.0) {
    // Predict the next pass's time from this render's own cost per primary ray. Its plan (the
    // placement) is already billed in total_seconds.
    const double per_ray =
        stats_.stage_seconds("trace") / double(std::max<uint64_t>(stats_.rays.camera - maps_.depth_rays, 1));
    // The final reconstruction too. Until one has been timed: 0.25 us per pixel and 0.4 us per
    // sample on 2 threads, fitted to the benchmark's final images (cubes 0.108 s for 87,530
    // samples, the kitchen 0.227 s for 405,412, at 640x480), scaled to the threads in use.
    const double threads = double(params_.analysis.threads > 0 ? params_.analysis.threads
                                                                : tbb::this_task_arena::max_concurrency());
    const double samples = double(samples_.size() + plan.new_image_samples);
    const double pixels = double(maps_.width) * double(maps_.height);
    const double reconstruction = image_pass_ >= 0
                                      ? stats_.stage_seconds("reconstruction") / double(image_pass_ + 1)
                                      : (0.25e-6 * pixels + 0.4e-6 * samples) * 2.0 / std::max(1.0, threads);
    const double predicted = per_ray * double(plan.primary_rays) + reconstruction;
    const double left = params_.time_budget - stats_.total_seconds;
    if (predicted > time_share * left) return false;
  }
  return true;
}

bool FourierRender::fit_last_pass() const {
  // The scheduled pass does not fit what is left of the budget: one last pass at the smallest
  // error between the last pass's and the scheduled one's that does (bisection in log E; the
  // rays grow monotonically as E falls), so that a budget is used rather than left up to
  // half unspent. Each trial's plan is billed to the render; a trial that finds nothing ends it.
  // The fitted pass may take 90% of the time left: its time is extrapolated from passes of
  // another size.
  const int pass = int(passes_.size());
  if (fitted_pass_ >= 0 || pass == 0) return false;
  float coarse = passes_.back().target_error, fine = error_of_pass(pass);
  float best = 0.0f;
  PlanCache best_plan;  // the finest trial that fitted, kept: planning it again cost the margin
  for (int step = 0; step < kFitSteps; ++step) {
    const float trial = std::sqrt(coarse * fine);
    fitted_pass_ = pass;
    fitted_error_ = trial;
    plan_cache_.pass = -1;
    const PassPlan& plan = planned().plan;
    if (plan.primary_rays > 0 && fits_budget(plan, kFitTimeShare)) {
      best = trial;
      coarse = trial;
      best_plan = std::move(plan_cache_);
      plan_cache_ = PlanCache();
    } else {
      fine = trial;
    }
  }
  // The later trials' own planning time came out of the margin: the kept plan must still fit
  // what is left (all of it now).
  if (best > 0.0f && fits_budget(best_plan.plan)) {
    fitted_error_ = best;
    plan_cache_ = std::move(best_plan);
    return true;
  }
  fitted_pass_ = -2;  // tried: nothing fits
  plan_cache_ = PlanCache();
  return false;
}

bool FourierRender::run_pass(const std::atomic<bool>* cancel, const ProgressFn& progress) {
  const int pass = int(passes_.size());
  const float target = error_of_pass(pass);
  const float scale = density_scale(target);

  const PlanCache& plan = planned();  // billed as placement when made
  auto t0 = Clock::now();
  // The pass works on a copy (a cancelled pass leaves the render as it was), in a buffer kept
  // from pass to pass: a fresh one each pass faulted its pages in anew (docs/adaptive.md, "First
  // image": a page fault costs about 9 us on the machines measured).
  std::vector<ImageSample>& samples = pass_samples_;
  const size_t count = samples_.size() + plan.added.size();
  if (samples.capacity() < count) samples.reserve(std::max(count, 2 * samples.capacity()));
  samples.assign(samples_.begin(), samples_.end());
  samples.insert(samples.end(), plan.added.begin(), plan.added.end());
  Image density = plan.density;
  // Work: every sample's missing lens samples, in list order (image order: coherent packets).
  const std::vector<uint32_t>& wanted = plan.wanted;
  std::vector<uint64_t> ray_start(samples.size() + 1, 0);
  for (size_t i = 0; i < samples.size(); ++i) ray_start[i + 1] = ray_start[i] + (wanted[i] - samples[i].lens_done);
  const uint64_t total_rays = ray_start.back();
  // Tasks are runs of whole image samples holding about kRaysPerTask new rays each.
  std::vector<size_t> task_start{0};
  for (size_t i = 0; i < samples.size(); ++i)
    if (ray_start[i + 1] - ray_start[task_start.back()] >= kRaysPerTask) task_start.push_back(i + 1);
  if (task_start.back() != samples.size()) task_start.push_back(samples.size());
  const double placement = seconds_since(t0);

  t0 = Clock::now();
  std::atomic<uint64_t> rays_done{0};
  std::atomic<bool> cancelled{false};
  std::vector<RayCounts> task_rays(task_start.size());
  const uint32_t lens_seed_x = sobol_dimension_seed(2, hash_keys(params_.analysis.seed, 0x1e25eedULL));
  const uint32_t lens_seed_y = sobol_dimension_seed(3, hash_keys(params_.analysis.seed, 0x1e25eedULL));
  // Through a pinhole a sample's paths would all see its one point, so that the measured noise's
  // paths integrate the light but not the pixel's area, which was left to the image samples
  // alone (cubes through a pinhole needed 5 times stratified's rays). Where samples are denser
  // than a pixel, they spread over the sample's share of it, on the sequence's first two
  // dimensions (a lens takes the next two). Sparser, the reconstruction's Gaussian is wider
  // than a pixel already, and a pixel-wide square only blurred. Spread with a lens too, cubes
  // read 3-7% and the kitchen 7-14% worse (docs/adaptive.md, "Lens samples").
  const bool spread = params_.pinhole_paths_spread && !(camera_.aperture_radius > 0.0f);
  const uint32_t film_seed_x = sobol_dimension_seed(0, hash_keys(params_.analysis.seed, 0xf11eedULL));
  const uint32_t film_seed_y = sobol_dimension_seed(1, hash_keys(params_.analysis.seed, 0xf11eedULL));
  const glm::vec2 image_size(float(density.width), float(density.height));
  tbb::task_arena arena(arena_concurrency(params_.analysis.threads));
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, task_start.size() - 1, 1), [&](const tbb::blocked_range<size_t>& r) {
      set_ftz_daz();
      std::vector<KeyedCameraSample> batch;
      std::vector<PathRadiance> radiance;
      for (size_t t = r.begin(); t != r.end(); ++t) {
        if (cancelled.load(std::memory_order_relaxed) || (cancel && cancel->load(std::memory_order_relaxed))) {
          cancelled = true;
          return;
        }
        batch.clear();
        for (size_t i = task_start[t]; i < task_start[t + 1]; ++i) {
          const ImageSample& s = samples[i];
          const uint64_t key = hash_keys(params_.analysis.seed, s.id, 0xf0c1ULL);
          // Samples per pixel along each axis around it, this pass: its paths spread over a
          // square of 1 / that; 0 where they do not spread.
          float per_axis = 0.0f;
          if (spread) {
            const int px = std::clamp(int(s.film.x), 0, density.width - 1), py = std::clamp(int(s.film.y), 0, density.height - 1);
            const float rho = density.at(px, py, 0);  // image samples per pixel
            if (rho >= 1.0f) per_axis = std::sqrt(rho);
          }
          for (uint32_t l = s.lens_done; l < wanted[i]; ++l) {
            KeyedCameraSample ks;
            ks.sample.film = s.film;
            if (per_axis > 0.0f) {
              const glm::vec2 j = glm::vec2(sobol_owen_seeded(l, 0, film_seed_x), sobol_owen_seeded(l, 1, film_seed_y)) + s.film_offset;
              ks.sample.film += (j - glm::floor(j) - 0.5f) / per_axis;
              // Reflected at the image's edges, so that no path sees past the frame.
              ks.sample.film = glm::abs(ks.sample.film);
              ks.sample.film = glm::min(ks.sample.film, glm::max(2.0f * image_size - ks.sample.film, 0.0f));
            }
            // The sample's own stratified lens sequence (one scramble for all samples), shifted
            // on the torus by the sample's offset.
            const glm::vec2 u = glm::vec2(sobol_owen_seeded(l, 2, lens_seed_x), sobol_owen_seeded(l, 3, lens_seed_y)) + s.lens_offset;
            ks.sample.lens = u - glm::floor(u);
            ks.rng_key = key;
            ks.index = l;
            batch.push_back(ks);
          }
        }
        radiance.resize(batch.size());
        trace_camera_samples(context_, camera_, TraceSettings{params_.bounces}, batch, radiance, task_rays[t]);
        size_t k = 0;
        for (size_t i = task_start[t]; i < task_start[t + 1]; ++i) {
          ImageSample& s = samples[i];
          for (uint32_t l = s.lens_done; l < wanted[i]; ++l, ++k) {
            s.radiance_sum += radiance[k].radiance;
            s.coverage_sum += radiance[k].coverage;
            s.normal_sum += radiance[k].normal;
            s.albedo_sum += radiance[k].albedo;
            const float y = luminance(radiance[k].radiance);
            s.luminance_sum += y;
            s.luminance_sq_sum += y * y;
            s.nets.add(l, y);
          }
          s.lens_done = wanted[i];
        }
        const uint64_t done = rays_done.fetch_add(batch.size()) + batch.size();
        if (progress && total_rays > 0) progress(float(double(done) / double(total_rays)));
      }
    });
  });
  if (cancelled) return false;
  const double trace = seconds_since(t0);

  std::swap(samples_, pass_samples_);  // the old samples' buffer serves the next pass
  update_measured_variance();
  update_refinement_floor(density);
  sampled_density_ = std::move(density);
  for (const RayCounts& r : task_rays) stats_.rays += r;
  stats_.add_stage("placement", placement);
  stats_.add_stage("trace", trace);
  stats_.image_samples = samples_.size();
  stats_.total_seconds += placement + trace;
  plan_cache_ = PlanCache();
  passes_.push_back({target, scale, stats_.total_seconds, stats_.rays.camera, uint64_t(samples_.size())});
  return true;
}

void FourierRender::run(const std::atomic<bool>* cancel, const ProgressFn& progress) {
  while (!finished())
    if (!run_pass(cancel, progress)) return;
}

void NoiseTally::add(uint32_t n, double luminance_sum, double luminance_sq_sum) {
  if (n < 1) return;
  const double mean = luminance_sum / double(n);
  const double sq = std::max(0.0, luminance_sq_sum - double(n) * mean * mean);
  if (!std::isfinite(sq) || !std::isfinite(mean)) return;
  squares += sq;
  dof += double(n) - 1.0;
  sum += luminance_sum;
  count += double(n);
}

void LensNets::add(uint32_t index, float y) {
  if (index == 0) {
    a += y;
  } else if (index == 1) {
    b += y;
  } else {
    c += y;
    const uint32_t n = index + 1;
    if ((n & (n - 1)) == 0) {  // n = 4P: [0, 2P) and [2P, 4P) are the next power's nets
      a += b;
      b = c;
      c = 0.0f;
    }
  }
}

uint32_t LensNets::net_size(uint32_t n) {
  if (n < 2) return 0;
  uint32_t p = 1;
  while (p <= n / 4) p *= 2;
  return p;
}

void NoiseTally::add_nets(uint32_t n, const LensNets& s) {
  const uint32_t p = LensNets::net_size(n);
  if (p == 0) return;
  const double d = (double(s.a) - double(s.b)) / double(p);
  if (!std::isfinite(d)) return;
  net_squares += 0.5 * double(p) * d * d;
  nets += 1.0;
}

void NoiseTally::add(const NoiseTally& other) {
  squares += other.squares;
  net_squares += other.net_squares;
  nets += other.nets;
  dof += other.dof;
  sum += other.sum;
  count += other.count;
}

double NoiseTally::relative(double pooled_squares, double degrees) const {
  if (!(degrees > 0.0) || !(count > 0.0)) return 0.0;
  const double mean = sum / count;
  const double r = pooled_squares / degrees / (mean * mean + 0.01);
  return std::isfinite(r) ? r : 0.0;
}

double NoiseTally::relative_net_variance() const { return relative(net_squares, nets); }

double NoiseTally::relative_stratified_variance() const {
  const double path = relative_variance();
  if (nets < kTrustedNets) return path;
  return std::max(relative_net_variance(), kNetsFloor * path);
}

double NoiseTally::relative_variance() const { return relative(squares, dof); }

void FourierRender::update_measured_variance() {
  const int cx_n = (maps_.width + kNoiseCell - 1) / kNoiseCell, cy_n = (maps_.height + kNoiseCell - 1) / kNoiseCell;
  std::vector<NoiseTally> tally(size_t(cx_n) * cy_n);
  for (const ImageSample& s : samples_) {
    const int cx = std::clamp(int(s.film.x) / kNoiseCell, 0, cx_n - 1), cy = std::clamp(int(s.film.y) / kNoiseCell, 0, cy_n - 1);
    NoiseTally& cell = tally[size_t(cy) * cx_n + cx];
    cell.add(s.lens_done, s.luminance_sum, s.luminance_sq_sum);
    cell.add_nets(s.lens_done, s.nets);
  }
  measured_variance_ = Image(cx_n, cy_n, 4, 0.0f);
  for (int cy = 0; cy < cy_n; ++cy)
    for (int cx = 0; cx < cx_n; ++cx) {
      NoiseTally around;
      for (int y = std::max(0, cy - 1); y <= std::min(cy_n - 1, cy + 1); ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(cx_n - 1, cx + 1); ++x) around.add(tally[size_t(y) * cx_n + x]);
      measured_variance_.at(cx, cy, 0) = float(std::min(around.relative_variance(), 1e9));
      measured_variance_.at(cx, cy, 1) = float(std::min(around.dof, 1e9));
      measured_variance_.at(cx, cy, 2) = float(std::min(around.relative_stratified_variance(), 1e9));
      measured_variance_.at(cx, cy, 3) = around.dof > 0.0 ? float(std::min(around.squares / around.dof, 1e30)) : 0.0f;
    }
}

void FourierRender::update_refinement_floor(const Image& density) {
  if (!params_.refinement.enabled) return;
  // Called before the pass is recorded: passes_.size() is its index. No floor after the last
  // pass: the schedule's, or the one fitted to a budget.
  const int pass = int(passes_.size());
  const float half_step = std::exp2(0.5f / kPassesPerHalving);
  if (error_of_pass(pass) > params_.refinement.start_error * half_step) return;
  if ((params_.stop_at_target && pass + 1 >= passes_in_schedule_) || (fitted_pass_ >= 0 && pass >= fitted_pass_)) return;
  const auto t0 = Clock::now();
  // Kept from pass to pass: fresh pages cost more than the work (docs/adaptive.md, "First image").
  std::vector<RefinementSample>& summary = refinement_samples_;
  summary.assign(samples_.size(), RefinementSample());
  for (size_t i = 0; i < samples_.size(); ++i) {
    const ImageSample& s = samples_[i];
    RefinementSample& r = summary[i];
    r.film = s.film;
    r.lens_samples = s.lens_done;
    if (s.lens_done == 0) continue;
    r.mean = s.luminance_sum / float(s.lens_done);
    // The noise cell's pooled variance of one path, made absolute at the sample's own mean.
    const float pooled = measured_at(s.film).x * (r.mean * r.mean + 0.01f);
    r.squared_error = refinement_squared_error(s.lens_done, s.luminance_sum, s.luminance_sq_sum, pooled);
  }
  raise_refinement_floor(summary, density, params_.analysis.max_lens_spp, params_.analysis.max_image_spp,
                         params_.refinement, refinement_floor_);
  const double seconds = seconds_since(t0);
  stats_.add_stage("refinement", seconds);
  stats_.total_seconds += seconds;
}

const float* FourierRender::measured_cell(glm::vec2 film) const {
  if (measured_variance_.width == 0) return nullptr;
  const int cx = std::clamp(int(film.x) / kNoiseCell, 0, measured_variance_.width - 1);
  const int cy = std::clamp(int(film.y) / kNoiseCell, 0, measured_variance_.height - 1);
  return &measured_variance_.pixels[(size_t(cy) * size_t(measured_variance_.width) + size_t(cx)) * size_t(measured_variance_.channels)];
}

float FourierRender::measured_path_variance(glm::vec2 film) const {
  const float* cell = measured_cell(film);
  return cell ? cell[3] : 0.0f;
}

glm::vec3 FourierRender::measured_at(glm::vec2 film) const {
  const float* cell = measured_cell(film);
  return cell ? glm::vec3(cell[0], cell[1], cell[2]) : glm::vec3(0.0f);
}

void FourierRender::ensure_image() const {
  if (image_pass_ == int(passes_.size()) && !image_taken_) return;
  const auto t0 = Clock::now();
  image_ = reconstruct();
  image_pass_ = int(passes_.size());
  image_taken_ = false;
  const double seconds = seconds_since(t0);
  stats_.add_stage("reconstruction", seconds);
  stats_.total_seconds += seconds;
}

RenderResult FourierRender::result() const {
  ensure_image();
  RenderResult out = image_;
  out.stats = stats_;
  return out;
}

RenderResult FourierRender::take_result() {
  ensure_image();
  RenderResult out = std::move(image_);
  image_ = RenderResult();
  image_taken_ = true;
  out.stats = stats_;
  return out;
}

RenderResult FourierRender::reconstruct() const {
  RenderResult out;
  const int w = maps_.width, h = maps_.height;
  std::vector<glm::vec2> positions(samples_.size());
  // Per sample: mean radiance (3), coverage, normal (3), albedo (3).
  constexpr int kChannels = 10;
  std::vector<float> values(samples_.size() * kChannels);
  // Each sample's mean has variance sigma^2 / n_l: its inverse-variance weight is n_l.
  std::vector<float> confidence(samples_.size());
  // Per sample, for the bright-neighbour limit: its mean luminance plus three standard errors of
  // it, from the noise cell's pooled variance of one path. Its own mean alone was the limit's
  // witness, and a sample whose one path found its light blocked made its pixel black (a
  // pinhole's kitchen was speckled with them).
  std::vector<float> witness(samples_.size());
  // And its mean less three standard errors, from the larger of its own paths' variance and the
  // cell's: a firefly's sample, one path of which carries it, reads near 0 here.
  std::vector<float> low_witness(samples_.size());
  out.beauty = Image(w, h, 4);
  out.normal = Image(w, h, 3);
  out.albedo = Image(w, h, 3);
  // One arena for the packing, the reconstruction and the normals' normalisation: the packing
  // runs in parallel too (at the first pass's density it and the old unpacking took a third of
  // the reconstruction on one thread).
  constexpr size_t kChunk = 8192;
  // The samples in the order of the 8x8-pixel cells they lie in (row by row of cells), so that a
  // pixel's neighbours lie side by side in memory: in the order the passes made them, a fit's
  // reads of their positions, weights and values missed the cache (3% of the reconstruction).
  constexpr int kCell = 8;
  const int cells_x = (w + kCell - 1) / kCell, cells_y = (h + kCell - 1) / kCell;
  // A coordinate's cell, clamped to the image (NaN to 0) before it becomes an integer.
  const auto cell_along = [](float v, int cells) {
    const float clamped = v >= 0.0f ? std::min(v, float(cells * kCell - 1)) : 0.0f;
    return std::min(int(clamped) / kCell, cells - 1);
  };
  std::vector<uint32_t> spatial(samples_.size());
  {
    std::vector<uint32_t> cell_of(samples_.size()), first(size_t(cells_x) * cells_y + 1, 0);
    for (size_t i = 0; i < samples_.size(); ++i) {
      const int cx = cell_along(samples_[i].film.x, cells_x);
      const int cy = cell_along(samples_[i].film.y, cells_y);
      cell_of[i] = uint32_t(cy * cells_x + cx);
      ++first[cell_of[i] + 1];
    }
    for (size_t c = 1; c < first.size(); ++c) first[c] += first[c - 1];
    for (size_t i = 0; i < samples_.size(); ++i) spatial[first[cell_of[i]]++] = uint32_t(i);
  }
  with_threads(params_.analysis.threads, [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, samples_.size(), kChunk), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const ImageSample& s = samples_[spatial[i]];
        positions[i] = s.film;
        const float inv = s.lens_done > 0 ? 1.0f / float(s.lens_done) : 0.0f;
        const glm::vec3 l = s.radiance_sum * inv, n = s.normal_sum * inv, a = s.albedo_sum * inv;
        const float v[kChannels] = {l.x, l.y, l.z, s.coverage_sum * inv, n.x, n.y, n.z, a.x, a.y, a.z};
        std::copy(v, v + kChannels, values.begin() + ptrdiff_t(i * kChannels));
        confidence[i] = float(std::max(1u, s.lens_done));
        const float pooled = measured_path_variance(s.film);
        witness[i] = luminance(l) + 3.0f * std::sqrt(pooled / confidence[i]);
        const float own = path_variance(s.lens_done, s.luminance_sum, s.luminance_sq_sum);
        low_witness[i] = std::max(0.0f, luminance(l) - 3.0f * std::sqrt(std::max(own, pooled) / confidence[i]));
      }
    });
    const SampleIndex index(positions, w, h, confidence);
    ReconstructionParams rp = params_.reconstruction;
    rp.radiance_channels = 3;  // the bright-neighbour limit: an emitter's edge does not bleed
    Image* const layers[3] = {&out.beauty, &out.normal, &out.albedo};
    reconstruct_into(index, values, kChannels, rp, layers, witness, params_.firefly_limit ? std::span<const float>(low_witness) : std::span<const float>());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, size_t(w) * size_t(h), kChunk), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t p = r.begin(); p != r.end(); ++p) {
        float* const normal = &out.normal.pixels[p * 3];
        const glm::vec3 n(normal[0], normal[1], normal[2]);
        const float len = glm::length(n);
        const glm::vec3 unit = len > 1e-12f ? n / len : glm::vec3(0.0f);
        for (int c = 0; c < 3; ++c) normal[c] = unit[c];
      }
    });
  });
  out.depth = maps_.depth;
  return out;
}

Image FourierRender::samples_per_pixel() const {
  return sum_over_pixels(samples_, maps_.width, maps_.height, [](const ImageSample&) { return 1.0f; });
}

Image FourierRender::rays_per_pixel() const {
  return sum_over_pixels(samples_, maps_.width, maps_.height, [](const ImageSample& s) { return float(s.lens_done); });
}

std::vector<glm::vec2> FourierRender::sample_positions() const {
  std::vector<glm::vec2> out;
  out.reserve(samples_.size());
  for (const ImageSample& s : samples_) out.push_back(s.film);
  return out;
}

std::vector<uint32_t> FourierRender::sample_lens_counts() const {
  std::vector<uint32_t> out;
  out.reserve(samples_.size());
  for (const ImageSample& s : samples_) out.push_back(s.lens_done);
  return out;
}

FourierEstimate estimate_fourier_render(const AnalysisMaps& maps, const FourierParams& params, bool has_lens) {
  FourierEstimate estimate;
  if (maps.width <= 0 || maps.height <= 0) return estimate;
  const float target = clamp_error(params.analysis.target_error);
  const float first = std::max(clamp_error(params.first_pass_error), target);
  const SafeDensity safe(maps.density, params.reconstruction.neighbours);
  const Image density = safe.at_scale(density_scale_at(target));
  const Image first_density = safe.at_scale(density_scale_at(first));
  const float pilot = float(std::min<uint32_t>(kPilotLensSamples, uint32_t(std::max(1, params.analysis.max_lens_spp))));
  double samples = 0.0, rays = 0.0;
  for (size_t i = 0; i < density.pixels.size(); ++i) {
    const float d = density.pixels[i], d_first = std::min(first_density.pixels[i], d);
    const float n = lens_samples_for(maps.lens_variance.pixels[i] / std::max(1.0f, d), target, params.analysis.max_lens_spp, has_lens);
    samples += double(d);
    rays += double(d_first) * double(std::max(n, pilot)) + double(d - d_first) * double(n);
  }
  estimate.image_samples = samples;
  estimate.primary_rays = rays + double(maps.depth_rays);
  return estimate;
}

RenderResult render_fourier(const SceneContext& context, const Camera& camera, const FourierParams& params,
                            const ProgressFn& progress) {
  FourierRender render(context, camera, params);
  render.run(nullptr, progress);
  return render.result();
}

}  // namespace fdof
