// The adaptive renderer, method `fourier` (Soler et al. 2009, Sections 3.1 and 3.4): image
// samples placed by the analysis' density rho, n_l lens samples at each through the shared
// radiance estimator, and a reconstruction from the K nearest samples.
//
// Progressive: passes of decreasing target error E_p = E * 2^((P-1-p)/2). Pass p keeps every image
// sample of the passes before, adds those of its higher density, and gives every sample the
// lens samples its E_p asks for, continuing each sample's stratified lens sequence. Below the
// reference error the density grows as kDensityReferenceError / E so that the render keeps
// converging (the paper's density alone leaves an interpolation floor); see docs/method.md.
#pragma once
#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include "core/analysis.h"
#include "core/jump_refinement.h"
#include "core/reconstruction.h"
#include "core/sample_placement.h"
#include "core/render.h"

namespace fdof {

// The target error at which the image density is the analysis' Eq. 5 density; at E the
// density is scaled by kDensityReferenceError / E.
constexpr float kDensityReferenceError = 0.05f;

// What one image sample's lens samples are asked for in a pass, before the pass shares them out.
struct LensAsk {
  float analysis_count = 1.0f;  // for the analysis' lens variance (lens_samples_for)
  float noise_count = 0.0f;     // for its measured noise at the pass's E (noise_samples_unclamped)
  float density = 1.0f;         // image samples per pixel where it lies (> 0)
};

struct FourierParams {
  AnalysisParams analysis;               // grid, N_s, N_l, final target error E, seed, threads
  ReconstructionParams reconstruction;   // K and the Gaussian's width
  JumpRefinementParams refinement;       // density floors where the samples disagree with the analysis
  int bounces = 1;                       // indirect bounces of the radiance estimator
  float first_pass_error = 1.6f;         // E of the first pass: a coarse, fast preview
  bool stop_at_target = true;            // false: passes go on below E until a budget stops them
  double time_budget = 0.0;              // seconds, 0 = none: stop after the last pass that fits
  uint64_t ray_budget = 0;               // primary rays, 0 = none: stop after the last pass that fits
  // Through a pinhole, where samples are denser than one per pixel: a sample's paths spread over
  // its share of the pixel (a square of the spacing, 1 / sqrt(rho) pixels, about its point), so
  // that its estimate is of the pixel's area as stratified's samples are, not of one point.
  // false: every path at the sample's point (with a lens, always).
  bool pinhole_paths_spread = true;
  // A sample that reads above 4 times the mean of its 24-pixel block, and that one path may carry
  // (its mean less 3 standard errors under half of it, from the larger of its own paths' variance
  // and its noise cell's) or that lies in no bright region of sure samples (a point on a glint
  // smaller than the spacing), enters the fits of the pixels it does not lie in no brighter than
  // 4 times their median neighbour: a firefly is a dot, not a blotch (reconstruct_into, which
  // the low witness turns on). false: no low witness, no limit.
  bool firefly_limit = true;
  // The measured-noise term's lens samples shared out over the image by Neyman's allocation
  // (neyman_noise_scale): the image's error for fewer rays, more where a sample stands for many
  // pixels or its noise is low, fewer where it is high. false: each sample's noise at E (equal
  // error per pixel).
  bool neyman_noise_samples = true;
};

// One finished pass; times and counts are totals since the render started (analysis included).
struct FourierPass {
  float target_error = 0.0f;
  float density_scale = 0.0f;
  double seconds = 0.0;
  uint64_t primary_rays = 0;
  uint64_t image_samples = 0;
};

// What a pass will cost before it runs.
struct PassPlan {
  float target_error = 0.0f;
  float density_scale = 0.0f;
  uint64_t new_image_samples = 0;
  uint64_t primary_rays = 0;  // lens samples it adds, over old and new image samples
};

// An image sample's lens samples are points 0, 1, 2, ... of one (0,2)-sequence, and any block
// [P, 2P) of it (P a power of two) is a net of P points, as is the prefix [0, P) (both shifted on
// the torus by the sample's offset, which keeps them stratified). Their two means
// are two stratified estimates of the lens integral, so their difference measures the error of
// the sample's own stratified estimate, not the variance of a single path. `a` holds the
// luminance of lens samples [0, P), `b` of [P, 2P) and `c` of [2P, n), P being the largest power
// of two with 2P <= n (none below n = 2).
struct LensNets {
  float a = 0.0f, b = 0.0f, c = 0.0f;
  // Lens sample `index` (the n-th is index n - 1, added in order) of luminance y.
  void add(uint32_t index, float y);
  // P for n lens samples; 0 below 2.
  static uint32_t net_size(uint32_t n);
};

class FourierRender {
 public:
  // Runs the analysis (its time counts in the render's).
  FourierRender(const SceneContext& context, const Camera& camera, const FourierParams& params,
                AnalysisCache* cache = nullptr);

  PassPlan plan_next_pass() const;
  // Whether the schedule (target reached) or a budget says to stop before the next pass.
  bool finished() const;
  // Runs the next pass. Returns false when cancelled (the pass is discarded).
  bool run_pass(const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});
  // Runs passes until finished().
  void run(const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});

  // The reconstructed image and aovs; stats with stages analysis, placement, trace, reconstruction.
  // Reconstructs on the first call after a pass (its time is added to the render's).
  RenderResult result() const;
  // The same, moved out rather than copied (13 MB at 640x480: the viewer's worker hands every
  // pass's image to the UI thread). A later result() or take_result() reconstructs again.
  RenderResult take_result();
  const AnalysisMaps& maps() const { return maps_; }
  const std::vector<FourierPass>& passes() const { return passes_; }
  const RenderStats& stats() const { return stats_; }
  // samples.Y: image samples whose position lies in each pixel.
  Image samples_per_pixel() const;
  // rays.Y: the primary rays (lens samples) traced so far for the image samples whose position
  // lies in each pixel: where the render spent its rays. Sums to the camera rays less the
  // analysis's.
  Image rays_per_pixel() const;
  // Image-sample positions (pixels) and their lens sample counts, for overlays.
  std::vector<glm::vec2> sample_positions() const;
  std::vector<uint32_t> sample_lens_counts() const;

 private:
  struct ImageSample {
    glm::vec2 film{0.0f};
    uint64_t id = 0;
    uint32_t lens_done = 0;
    float round_u = 0.0f;  // fixes the rounding of its fractional lens count, pass after pass
    glm::vec2 lens_offset{0.0f};  // toroidal shift of its lens sequence
    glm::vec2 film_offset{0.0f};  // toroidal shift of its paths' film points (pinhole_paths_spread)
    glm::vec3 radiance_sum{0.0f};
    float coverage_sum = 0.0f;
    glm::vec3 normal_sum{0.0f};
    glm::vec3 albedo_sum{0.0f};
    float luminance_sum = 0.0f;     // of the lens samples' radiance, for the measured variance
    float luminance_sq_sum = 0.0f;
    LensNets nets;                  // the same luminance by blocks of its lens sequence
  };
  // The measured relative variance of one path's radiance, pooled over the image samples of
  // 3x3 cells of kNoiseCell pixels: light-sampling noise that the analysis does not model.
  void update_measured_variance();
  // Raises refinement_floor_ where this pass's samples show what the analysis missed (stage
  // `refinement`, core/jump_refinement.h).
  void update_refinement_floor(const Image& density);
  // (pooled variance of one path, its pooled degrees of freedom, relative_stratified_variance) at
  // a film point; zeros before the first pass.
  glm::vec3 measured_at(glm::vec2 film) const;
  // The noise cell's pooled variance of one path's luminance (absolute); 0 before the first pass.
  float measured_path_variance(glm::vec2 film) const;
  // The noise cell's channels of measured_variance_ at a film point; nullptr before the first pass.
  const float* measured_cell(glm::vec2 film) const;
  float error_of_pass(int pass) const;
  float density_scale(float target_error) const;
  LensAsk lens_ask(const ImageSample& s, float target_error, const Image& density) const;
  uint32_t lens_count(const ImageSample& s, const LensAsk& ask, double neyman_scale) const;
  ImageSample make_sample(const PlacedSample& p) const;
  RenderResult reconstruct() const;

  const SceneContext& context_;
  Camera camera_;
  FourierParams params_;
  AnalysisMaps maps_;
  std::vector<ImageSample> samples_;
  std::vector<ImageSample> pass_samples_;  // the running pass's copy of samples_ (and its new ones)
  std::vector<FourierPass> passes_;
  mutable RenderStats stats_;  // mutable: result() adds the reconstruction time
  // The reconstruction, made when asked for (result()) and kept until the next pass; its time
  // counts in the render's.
  mutable RenderResult image_;
  mutable int image_pass_ = -1;
  mutable bool image_taken_ = false;  // take_result() moved image_ out
  void ensure_image() const;          // reconstructs image_ unless it holds the last pass's
  // The next pass's plan, kept between plan_next_pass() and run_pass().
  struct PlanCache {
    int pass = -1;
    PassPlan plan;
    Image density;
    std::vector<ImageSample> added;  // the pass's new samples, before tracing
    std::vector<uint32_t> wanted;    // lens samples each sample (old, then added) has after the pass
  };
  mutable PlanCache plan_cache_;
  mutable SafeDensity safe_density_;  // the analysis density's windows, for every pass's plan
  const PlanCache& planned() const;
  // Whether a pass of this plan fits the ray budget, and its predicted time `time_share` of the
  // time left.
  bool fits_budget(const PassPlan& plan, double time_share = 1.0) const;
  // Under a budget that the next scheduled pass exceeds: plans one last pass at an error
  // between it and the last pass's that fits; false if none does.
  bool fit_last_pass() const;
  static constexpr int kFitSteps = 4;
  static constexpr double kFitTimeShare = 0.9;
  mutable int fitted_pass_ = -1;  // the fitted last pass's index; -1 none yet, -2 tried, none fits
  mutable float fitted_error_ = 0.0f;
  Image sampled_density_;  // the density the samples so far were placed at (empty: none yet)
  Image measured_variance_;  // per noise cell: measured_at's three, measured_path_variance; empty before the first pass
  Image refinement_floor_;   // per refinement cell: the density the next passes place at least
  std::vector<RefinementSample> refinement_samples_;  // what it reads of samples_, a buffer kept
  int passes_in_schedule_ = 1;  // passes down to the target error
};

// What a fourier render to the parameters' target error E plans from its analysis alone, before
// it has measured any noise: the image samples it places (the map's rho scaled by
// kDensityReferenceError / E and made reconstruction-safe, as its last pass places them) and their
// lens samples by the analysis' lens variance (at least the pilot's on the first pass's samples),
// with the analysis's own camera rays. The render then adds lens samples where the
// light-sampling noise it measures asks for more (which the analysis does not predict), takes
// fewer where that noise is far below the prediction, and adds image samples where its samples
// show jumps the density does not resolve (the refinement).
struct FourierEstimate {
  double image_samples = 0.0;
  double primary_rays = 0.0;
};
FourierEstimate estimate_fourier_render(const AnalysisMaps& maps, const FourierParams& params, bool has_lens);

// Renders with the parameters' schedule and budgets in one call.
RenderResult render_fourier(const SceneContext& context, const Camera& camera, const FourierParams& params,
                            const ProgressFn& progress = {});

// The light-sampling noise of a region, from the lens samples of its image samples: the
// within-sample squared deviations and their degrees of freedom, pooled before being made
// relative to the region's mean. Light-sampling noise is heavy-tailed (a light picked with small
// probability that lights the region), and an image sample of 2 lens samples mostly sees none
// of the tail: averaging per-sample relative variances read a tail of probability p about 1/p^2
// times too low, where pooled squares are unbiased.
struct NoiseTally {
  double squares = 0.0;  // sum over image samples of sum_l (y_l - mean)^2
  double dof = 0.0;      // sum of (n - 1)
  double sum = 0.0;      // sum of every lens sample's luminance
  double count = 0.0;    // lens samples
  // Over the image samples of 2 or more lens samples: P (mean_a - mean_b)^2 / 2 from their two
  // nets of P points (LensNets), and how many there are. For noise that is independent from path
  // to path it estimates the variance of one path, as `squares / dof` does; where the lens
  // samples are stratified against the variation (a blurred texture, an edge across the
  // aperture) it is lower: about P times the variance of a P-point estimate, mostly above it,
  // since two complementary nets' errors tend to cancel, so that their difference overstates
  // each (not always: see relative_stratified_variance).
  double net_squares = 0.0;
  double nets = 0.0;
  // An image sample's n lens samples by the sum and the sum of squares of their luminance.
  void add(uint32_t n, double luminance_sum, double luminance_sq_sum);
  void add_nets(uint32_t n, const LensNets& nets);
  void add(const NoiseTally& other);
  // The pooled variance over (mean^2 + 0.01), the relMSE normalisation; 0 without dof.
  double relative_variance() const;
  // The same from the nets: the variance per path that the stratified estimates show; 0 without nets.
  double relative_net_variance() const;
  // What the noise term uses: the nets' variance, but not below kNetsFloor of the path's, and the
  // path's alone below kTrustedNets image samples with nets. Each sample gives its nets one
  // degree of freedom (the path's variance has n - 1 of them), and with 16 a reading below half
  // the truth came 2-3 times as often as the path's (a review measured 5-14% of pools against
  // 0-5.5%). The floor: with one scramble for the whole render, an integrand whose variation
  // lines up with the two nets can make them read below the error (down to 0.29 of it in 93 of
  // 1,600 cases over scramble seeds, in a review). A quarter of the path's variance bounds that
  // loss; it gives up some of the gain with nets of 16 or more (which read 0.17-0.28 of it in the
  // tests), but stays above the true error there.
  static constexpr double kTrustedNets = 64.0;
  static constexpr double kNetsFloor = 0.25;
  double relative_stratified_variance() const;

 private:
  // Squares pooled over `degrees` degrees of freedom, over (mean^2 + 0.01); 0 without them.
  double relative(double pooled_squares, double degrees) const;
};

// Lens samples per image sample for a measured relative variance per path: n = sigma^2 / (rho E^2),
// the error of n independent paths (the nets' variance makes it the error of n stratified ones).
float noise_samples_for(float variance, float target_error, int max_lens_spp);
// The same before its clamp to [1, max_lens_spp]: >= 0, finite (1e30 for a non-finite variance).
float noise_samples_unclamped(float variance, float target_error);

// Neyman's allocation of the noise term's lens samples: the fewest for the image's error. A
// sample asking n for error E at density rho adds about E^2 n / (rho m) to the pixels' summed
// relMSE with m lens samples; for a given sum, the total of m is least with m proportional to
// sqrt(n / rho), clamped to [1, max_lens_spp] (docs/adaptive.md, "Sharing the noise term's
// samples"). The scale c, m = c sqrt(n / rho), gives the summed error of the equal-error counts
// m = n (each clamped likewise): E^2 per pixel on the mean, where those give E^2 in every pixel.
// 0 where no sample asks for any.
double neyman_noise_scale(std::span<const LensAsk> asks, int max_lens_spp);
// A sample's noise-term count: c sqrt(n / rho) for a scale c > 0, else n (equal error per
// pixel), clamped to [1, max_lens_spp].
float allocated_noise_samples(const LensAsk& ask, double neyman_scale, int max_lens_spp);

// Lens samples per image sample for relative lens variance `variance` at target error E:
// n_l = k (sigma^2)^(1/1.5), k = E^(-4/3), clamped to [1, max_lens_spp] (1 for a pinhole).
float lens_samples_for(float variance, float target_error, int max_lens_spp, bool has_lens);

}  // namespace fdof
