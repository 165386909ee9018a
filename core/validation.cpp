#include "core/validation.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <stdexcept>

#include "core/material.h"
#include "core/sampling.h"

namespace fdof {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool is_power_of_two(size_t n) { return n > 0 && (n & (n - 1)) == 0; }

template <class Body>
void parallel_rows(int begin, int end, int threads, Body&& body) {
  if (end <= begin) return;
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, 1), [&](const tbb::blocked_range<int>& r) {
      set_ftz_daz();
      for (int row = r.begin(); row != r.end(); ++row) body(row);
    });
  });
}

// The 64-point transforms of measure_bandwidth with every table precomputed. The window is
// real, so two rows go through one complex FFT, and by Hermitian symmetry only the columns
// kx = 0..32 of the row spectra need a column FFT: 65 transforms instead of 128.
struct Window64 {
  static constexpr int N = kBandwidthWindow;
  static constexpr int H = N / 2 + 1;  // kept columns
  std::array<std::complex<double>, N / 2> twiddle;  // exp(-2 pi i k / N)
  std::array<int, N> reversed;
  std::array<double, N> hann;
  // Half-spectrum bins (index kx * N + ky, kx in 0..32) but DC, by increasing radius, with
  // the number of full-spectrum bins each stands for (2 for 0 < kx < 32: itself and its mirror).
  struct Bin {
    int index;
    double weight;
    double radius;  // cycles per pixel
  };
  std::vector<Bin> bins;

  Window64() {
    for (int k = 0; k < N / 2; ++k) twiddle[size_t(k)] = std::polar(1.0, -2.0 * kPi * k / N);
    int bits = 0;
    while ((1 << bits) < N) ++bits;
    for (int i = 0; i < N; ++i) {
      int r = 0;
      for (int b = 0; b < bits; ++b) r |= ((i >> b) & 1) << (bits - 1 - b);
      reversed[size_t(i)] = r;
    }
    // Periodic Hann: sample 32 (the centre pixel) has weight 1.
    for (int i = 0; i < N; ++i) hann[size_t(i)] = 0.5 * (1.0 - std::cos(2.0 * kPi * i / N));
    for (int kx = 0; kx < H; ++kx)
      for (int ky = 0; ky < N; ++ky) {
        if (kx == 0 && ky == 0) continue;
        const int sx = kx >= N / 2 ? kx - N : kx;
        const int sy = ky >= N / 2 ? ky - N : ky;
        const double weight = (kx == 0 || kx == N / 2) ? 1.0 : 2.0;
        bins.push_back({kx * N + ky, weight, std::sqrt(double(sx * sx + sy * sy)) / N});
      }
    std::stable_sort(bins.begin(), bins.end(), [](const Bin& a, const Bin& b) { return a.radius < b.radius; });
  }

  void transform(std::complex<double>* d) const {
    for (int i = 0; i < N; ++i)
      if (i < reversed[size_t(i)]) std::swap(d[i], d[reversed[size_t(i)]]);
    for (int len = 2; len <= N; len <<= 1) {
      const int half = len / 2, step = N / len;
      for (int start = 0; start < N; start += len)
        for (int j = 0; j < half; ++j) {
          const std::complex<double> t = twiddle[size_t(j * step)] * d[start + j + half];
          d[start + j + half] = d[start + j] - t;
          d[start + j] += t;
        }
    }
  }
};

const Window64& window64() {
  static const Window64 w;
  return w;
}

double median_of(std::vector<double>& v) {
  if (v.empty()) return kNaN;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + long(mid), v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double upper = v[mid];
  const double lower = *std::max_element(v.begin(), v.begin() + long(mid));
  return 0.5 * (lower + upper);
}

}  // namespace

void fft(std::span<std::complex<double>> data, bool inverse) {
  const size_t n = data.size();
  if (!is_power_of_two(n)) throw std::invalid_argument("fft: size " + std::to_string(n) + " is not a power of two");
  for (size_t i = 1, j = 0; i < n; ++i) {
    size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(data[i], data[j]);
  }
  const double sign = inverse ? 1.0 : -1.0;
  for (size_t len = 2; len <= n; len <<= 1) {
    const size_t half = len / 2;
    for (size_t j = 0; j < half; ++j) {
      // Each twiddle from cos/sin directly: a recurrence would drift for long transforms.
      const std::complex<double> w = std::polar(1.0, sign * 2.0 * kPi * double(j) / double(len));
      for (size_t start = 0; start < n; start += len) {
        const std::complex<double> t = w * data[start + j + half];
        data[start + j + half] = data[start + j] - t;
        data[start + j] += t;
      }
    }
  }
  if (inverse)
    for (auto& v : data) v /= double(n);
}

void fft2d(std::span<std::complex<double>> data, int width, int height, bool inverse) {
  if (width <= 0 || height <= 0 || data.size() != size_t(width) * size_t(height))
    throw std::invalid_argument("fft2d: data size does not match width x height");
  for (int y = 0; y < height; ++y) fft(data.subspan(size_t(y) * size_t(width), size_t(width)), inverse);
  std::vector<std::complex<double>> column(static_cast<size_t>(height));
  for (int x = 0; x < width; ++x) {
    for (int y = 0; y < height; ++y) column[size_t(y)] = data[size_t(y) * size_t(width) + size_t(x)];
    fft(column, inverse);
    for (int y = 0; y < height; ++y) data[size_t(y) * size_t(width) + size_t(x)] = column[size_t(y)];
  }
}

Image luminance_image(const Image& rgb) {
  if (rgb.channels < 3) throw std::invalid_argument("luminance_image: needs at least three channels");
  Image out(rgb.width, rgb.height, 1);
  for (size_t p = 0; p < rgb.pixel_count(); ++p) {
    const float* c = &rgb.pixels[p * size_t(rgb.channels)];
    out.pixels[p] = luminance(glm::vec3(c[0], c[1], c[2]));
  }
  return out;
}

bool bandwidth_interior(const Image& luminance, int x, int y) {
  const int h = kBandwidthWindow / 2;
  return x >= h && y >= h && x <= luminance.width - 1 - h && y <= luminance.height - 1 - h;
}

namespace {

constexpr int kN = Window64::N, kH = Window64::H;
using WindowArray = std::array<double, kN * kN>;
using HalfSpectrum = std::array<std::complex<double>, kH * kN>;

void check_interior(const Image& luminance, int x, int y, const char* who) {
  if (!bandwidth_interior(luminance, x, y))
    throw std::invalid_argument(std::string(who) + ": pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                ") is closer than 32 pixels to a border");
}

struct WindowData {
  double energy = 0.0;       // sum of the windowed, mean-removed values squared
  double mean_square = 0.0;  // sum of the windowed luminance squared
};

// The window of pixel (x, y): luminance minus its Hann-weighted mean, times the Hann window.
// The mean is removed before windowing so that the DC bin holds (almost) nothing and the
// window's own spectrum around DC does not count as image detail.
WindowData fill_window(const Image& luminance, int x, int y, WindowArray& f) {
  const Window64& w = window64();
  const int x0 = x - kN / 2, y0 = y - kN / 2;
  const int stride = luminance.channels;
  auto lum = [&](int i, int j) {
    return double(luminance.pixels[(size_t(y0 + j) * luminance.width + size_t(x0 + i)) * stride]);
  };
  double sum_w = 0.0, sum_wl = 0.0;
  for (int j = 0; j < kN; ++j)
    for (int i = 0; i < kN; ++i) {
      const double wij = w.hann[size_t(i)] * w.hann[size_t(j)];
      sum_w += wij;
      sum_wl += wij * lum(i, j);
    }
  const double mean = sum_wl / sum_w;
  WindowData d;
  for (int j = 0; j < kN; ++j)
    for (int i = 0; i < kN; ++i) {
      const double wij = w.hann[size_t(i)] * w.hann[size_t(j)];
      const double l = lum(i, j);
      const double v = wij * (l - mean);
      f[size_t(j * kN + i)] = v;
      d.energy += v * v;
      d.mean_square += (wij * l) * (wij * l);
    }
  return d;
}

// Columns kx = 0..32 of the 2D transform of a real window, column kx at half[kx * N ...].
// Rows 2r and 2r+1 as the real and imaginary parts of one transform, then split by symmetry:
// A_k = (Z_k + conj Z_-k) / 2, B_k = (Z_k - conj Z_-k) / 2i.
void half_spectrum(const WindowArray& f, HalfSpectrum& half) {
  const Window64& w = window64();
  std::array<std::complex<double>, kN> z;
  for (int r = 0; r < kN / 2; ++r) {
    for (int i = 0; i < kN; ++i) z[size_t(i)] = {f[size_t(2 * r * kN + i)], f[size_t((2 * r + 1) * kN + i)]};
    w.transform(z.data());
    for (int kx = 0; kx < kH; ++kx) {
      const std::complex<double> zk = z[size_t(kx)], zm = std::conj(z[size_t((kN - kx) % kN)]);
      half[size_t(kx * kN + 2 * r)] = 0.5 * (zk + zm);
      half[size_t(kx * kN + 2 * r + 1)] = std::complex<double>(0.0, -0.5) * (zk - zm);
    }
  }
  for (int kx = 0; kx < kH; ++kx) w.transform(&half[size_t(kx * kN)]);
}

// The radius below which kBandwidthPercentile of sum(weight * power(bin)) lies, bins by radius.
template <class Power>
float percentile_radius(Power&& power) {
  const Window64& w = window64();
  double total = 0.0;
  for (const Window64::Bin& b : w.bins) total += b.weight * power(b.index);
  if (!(total > 0.0)) return 0.0f;
  const double target = kBandwidthPercentile * total;
  double cumulative = 0.0;
  for (const Window64::Bin& b : w.bins) {
    cumulative += b.weight * power(b.index);
    if (cumulative >= target) return float(b.radius);
  }
  return float(w.bins.back().radius);  // rounding: the last bin holds the remainder
}

}  // namespace

float measure_bandwidth(const Image& luminance, int x, int y) {
  check_interior(luminance, x, y, "measure_bandwidth");
  WindowArray f;
  const WindowData d = fill_window(luminance, x, y, f);
  if (!(d.energy > kNegligibleEnergy * d.mean_square)) return 0.0f;
  HalfSpectrum half;
  half_spectrum(f, half);
  return percentile_radius([&](int i) { return std::norm(half[size_t(i)]); });
}

CrossBandwidth measure_cross_bandwidth_detail(const Image& a, const Image& b, int x, int y) {
  check_interior(a, x, y, "measure_cross_bandwidth");
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("measure_cross_bandwidth: the two images differ in size");
  WindowArray fa, fb;
  const WindowData da = fill_window(a, x, y, fa), db = fill_window(b, x, y, fb);
  HalfSpectrum ha, hb;
  half_spectrum(fa, ha);
  half_spectrum(fb, hb);
  CrossBandwidth out;
  const Window64& w = window64();
  for (const Window64::Bin& bin : w.bins) {
    const double c = (ha[size_t(bin.index)] * std::conj(hb[size_t(bin.index)])).real();
    (c > 0.0 ? out.positive : out.negative) += bin.weight * std::abs(c);
  }
  // Parseval: the bins' sum of |X|^2 is N^2 times the window's sum of squares.
  out.mean_square = 0.5 * (da.mean_square + db.mean_square) * double(kN * kN);
  if (!(out.positive > kNegligibleCrossEnergy * out.mean_square) || !(out.positive > kCrossNoiseFactor * out.negative))
    return out;  // bandwidth 0: no signal above the noise
  out.bandwidth = percentile_radius([&](int i) {
    return std::max(0.0, (ha[size_t(i)] * std::conj(hb[size_t(i)])).real());
  });
  return out;
}

float measure_cross_bandwidth(const Image& a, const Image& b, int x, int y) {
  return measure_cross_bandwidth_detail(a, b, x, y).bandwidth;
}

int auto_bandwidth_stride(int width, int height, size_t max_windows) {
  const int nx = width - kBandwidthWindow, ny = height - kBandwidthWindow;  // interior pixels per axis
  if (nx <= 0 || ny <= 0) return 1;
  for (int s = 1;; ++s) {
    const size_t count = size_t((nx + s - 1) / s) * size_t((ny + s - 1) / s);
    if (count <= std::max<size_t>(max_windows, 1)) return s;
  }
}

namespace {

template <class Measure>
BandwidthMap bandwidth_map(const Image& luminance, int stride_pixels, int threads, Measure&& measure) {
  if (stride_pixels < 1) throw std::invalid_argument("measure_bandwidth_map: stride must be >= 1");
  BandwidthMap out;
  out.stride = stride_pixels;
  out.bandwidth = Image(luminance.width, luminance.height, 1, -1.0f);
  const int h = kBandwidthWindow / 2;
  const int last_x = luminance.width - 1 - h, last_y = luminance.height - 1 - h;
  if (last_x < h || last_y < h) return out;
  const int rows = (last_y - h) / stride_pixels + 1;
  parallel_rows(0, rows, threads, [&](int row) {
    const int y = h + row * stride_pixels;
    for (int x = h; x <= last_x; x += stride_pixels) out.bandwidth.at(x, y, 0) = measure(x, y);
  });
  out.measured = size_t(rows) * size_t((last_x - h) / stride_pixels + 1);
  return out;
}

}  // namespace

BandwidthMap measure_bandwidth_map(const Image& luminance, int stride_pixels, int threads) {
  return bandwidth_map(luminance, stride_pixels, threads, [&](int x, int y) { return measure_bandwidth(luminance, x, y); });
}

BandwidthMap measure_cross_bandwidth_map(const Image& a, const Image& b, int stride_pixels, int threads) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("measure_cross_bandwidth_map: the two images differ in size");
  return bandwidth_map(a, stride_pixels, threads, [&](int x, int y) { return measure_cross_bandwidth(a, b, x, y); });
}

BandwidthComparison compare_bandwidth(const Image& measured, const Image& predicted) {
  if (measured.width != predicted.width || measured.height != predicted.height)
    throw std::invalid_argument("compare_bandwidth: the maps differ in size");
  BandwidthComparison c;
  size_t conservative = 0;
  std::vector<double> ratios;
  for (int y = 0; y < measured.height; ++y)
    for (int x = 0; x < measured.width; ++x) {
      const double m = measured.at(x, y, 0);
      if (m < 0.0) continue;
      const double p = predicted.at(x, y, 0);
      ++c.pixels;
      if (p >= m) ++conservative;  // NaN predictions count as not conservative
      if (m > 0.0) {
        ++c.positive;
        if (std::isfinite(p)) ratios.push_back(p / m);
      }
    }
  c.conservative_fraction = c.pixels ? double(conservative) / double(c.pixels) : kNaN;
  c.median_ratio = median_of(ratios);
  return c;
}

Image window_max(const Image& map, int radius) {
  const int w = map.width, h = map.height;
  Image rows(w, h, 1), out(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float m = -3e38f;
      for (int i = std::max(0, x - radius); i <= std::min(w - 1, x + radius); ++i) m = std::max(m, map.at(i, y, 0));
      rows.at(x, y, 0) = m;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float m = -3e38f;
      for (int j = std::max(0, y - radius); j <= std::min(h - 1, y + radius); ++j) m = std::max(m, rows.at(x, j, 0));
      out.at(x, y, 0) = m;
    }
  return out;
}

std::vector<glm::vec2> lens_points(int count, uint64_t seed) {
  std::vector<glm::vec2> out(static_cast<size_t>(std::max(count, 0)));
  const uint32_t s2 = sobol_dimension_seed(2, seed), s3 = sobol_dimension_seed(3, seed);
  for (int i = 0; i < count; ++i)
    out[size_t(i)] = glm::vec2(sobol_owen_seeded(uint32_t(i), 2, s2), sobol_owen_seeded(uint32_t(i), 3, s3));
  return out;
}

uint64_t lens_pixel_seed(uint64_t seed, int x, int y) {
  return hash_keys(seed, uint64_t(uint32_t(x)), uint64_t(uint32_t(y)), 0x1e45a7f0ULL);
}

double relative_lens_variance(double variance, double reference_luminance) {
  return variance / (reference_luminance * reference_luminance + 0.01);
}

bool occlusion_truth(const SceneContext& context, const Camera& camera, glm::vec2 film_pixels,
                     std::span<const glm::vec2> lens, float depth_tolerance, RayCounts* rays) {
  if (!(camera.aperture_radius > 0.0f) || lens.empty()) return false;
  Camera pinhole = camera;
  pinhole.aperture_radius = 0.0f;
  // A miss is infinitely far: a lens ray that misses sees past the centre's point, one that
  // hits where the centre ray misses is a blocker.
  constexpr float kFar = std::numeric_limits<float>::infinity();
  auto first_depth = [&](const Ray& ray) {
    const Hit hit = context.tracer->intersect(ray.origin, ray.direction, ray.tmin);
    return hit.valid() ? view_depth(camera, ray.origin + hit.t * ray.direction) : kFar;
  };
  const float centre_depth = first_depth(generate_camera_ray(pinhole, film_pixels, glm::vec2(0.5f)));
  uint64_t traced = 1;
  bool occluded = false;
  for (const glm::vec2& l : lens) {
    const float depth = first_depth(generate_camera_ray(camera, film_pixels, l));
    ++traced;
    if (depth == kFar && centre_depth == kFar) continue;
    // Which mesh is hit does not matter: surfaces in contact (a box on a floor) meet at one
    // depth, and only a depth step means that part of the lens sees something else.
    const bool blocker = depth < (1.0f - depth_tolerance) * centre_depth;
    const bool past_edge = centre_depth < depth && depth - centre_depth > depth_tolerance * centre_depth;
    if (blocker || past_edge) {
      occluded = true;
      break;
    }
  }
  if (rays) rays->camera += traced;
  return occluded;
}

LensPixel measure_lens_pixel(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                             glm::vec2 film_pixels, std::span<const glm::vec2> lens, uint64_t rng_key,
                             LensRandom random, int streams) {
  if (streams < 1) throw std::invalid_argument("measure_lens_pixel: streams must be >= 1");
  LensPixel out;
  out.streams = streams;
  const size_t n = lens.size();
  double total = 0.0, pooled_m2 = 0.0;
  size_t pooled_dof = 0;
  // The stratified light samples of LensRandom::direct, the same for every lens point.
  std::array<glm::vec3, kDirectLightSamples> light_numbers;
  if (random == LensRandom::direct) {
    const uint64_t key = hash_keys(rng_key, 0xd14ec7ULL);
    const uint32_t s0 = sobol_dimension_seed(0, key), s1 = sobol_dimension_seed(1, key), s2 = sobol_dimension_seed(2, key);
    for (int k = 0; k < kDirectLightSamples; ++k)
      light_numbers[size_t(k)] = glm::vec3(sobol_owen_seeded(uint32_t(k), 0, s0), sobol_owen_seeded(uint32_t(k), 1, s1),
                                           sobol_owen_seeded(uint32_t(k), 2, s2));
  }
  for (int s = 0; s < streams; ++s) {
    const size_t begin = n * size_t(s) / size_t(streams), end = n * size_t(s + 1) / size_t(streams);
    const uint64_t stream_key = hash_keys(rng_key, uint64_t(s), 0xc0117a0ULL);
    double mean = 0.0, m2 = 0.0;
    int count = 0;
    for (size_t i = begin; i < end; ++i) {
      // One sample per call: the luminance of each path is needed, and estimate_radiance only
      // returns per-channel variances (the luminance's variance also needs their covariances).
      // Common: every lens sample of the stream replays the same path random numbers (key
      // (stream_key, 0)), so light sampling and bounces are the same across the lens.
      const CameraSample sample{film_pixels, lens[i]};
      double l = 0.0;
      if (random == LensRandom::direct) {
        l = luminance(trace_direct_light(context, generate_camera_ray(camera, sample.film, sample.lens), light_numbers, out.rays));
      } else {
        const RadianceEstimate est =
            random == LensRandom::common
                ? estimate_radiance(context, camera, settings, std::span<const CameraSample>(&sample, 1), stream_key, 0)
                : estimate_radiance(context, camera, settings, std::span<const CameraSample>(&sample, 1), rng_key,
                                    uint32_t(i));
        out.rays += est.rays;
        l = luminance(est.mean);
      }
      ++count;
      const double delta = l - mean;
      mean += delta / count;
      m2 += delta * (l - mean);
    }
    total += mean * count;
    if (count > 1) {
      pooled_m2 += m2;
      pooled_dof += size_t(count - 1);
    }
  }
  out.count = int(n);
  out.mean = n ? total / double(n) : 0.0;
  out.variance = pooled_dof ? pooled_m2 / double(pooled_dof) : 0.0;
  RayCounts truth_rays;
  out.occluded = occlusion_truth(context, camera, film_pixels, lens, 0.1f, &truth_rays);
  out.occlusion_rays = truth_rays.camera;
  return out;
}

LensMaps measure_lens_maps(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                           const Image& reference_luminance, const LensMeasureParams& params,
                           const ProgressFn& progress) {
  if (reference_luminance.width != camera.width || reference_luminance.height != camera.height)
    throw std::invalid_argument("measure_lens_maps: the reference luminance is not the camera's size");
  LensMaps out;
  out.samples = params.samples;
  out.streams = params.streams;
  out.variance = Image(camera.width, camera.height, 1);
  out.occluded = Image(camera.width, camera.height, 1);
  std::mutex mutex;
  int rows_done = 0;
  parallel_rows(0, camera.height, params.threads, [&](int y) {
    RayCounts rays;
    uint64_t occlusion_rays = 0;
    for (int x = 0; x < camera.width; ++x) {
      const uint64_t s = lens_pixel_seed(params.seed, x, y);
      const std::vector<glm::vec2> lens = lens_points(params.samples, s);
      const glm::vec2 film(x + 0.5f, y + 0.5f);
      const LensPixel p = measure_lens_pixel(context, camera, settings, film, lens, s, params.random, params.streams);
      const double l = reference_luminance.at(x, y, 0);
      out.variance.at(x, y, 0) = float(relative_lens_variance(p.variance, l));
      out.occluded.at(x, y, 0) = p.occluded ? 1.0f : 0.0f;
      rays += p.rays;
      occlusion_rays += p.occlusion_rays;
    }
    std::lock_guard<std::mutex> lock(mutex);
    out.rays += rays;
    out.occlusion_rays += occlusion_rays;
    ++rows_done;
    if (progress) progress(float(rows_done) / float(camera.height));
  });
  return out;
}

std::vector<double> average_ranks(std::span<const double> values) {
  const size_t n = values.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(n);
  for (size_t i = 0; i < n;) {
    size_t j = i + 1;
    while (j < n && values[order[j]] == values[order[i]]) ++j;
    const double rank = 0.5 * double(i + 1 + j);  // mean of ranks i+1 .. j
    for (size_t k = i; k < j; ++k) ranks[order[k]] = rank;
    i = j;
  }
  return ranks;
}

double spearman(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.size() < 2) return kNaN;
  const std::vector<double> ra = average_ranks(a), rb = average_ranks(b);
  const double mean = 0.5 * double(a.size() + 1);  // the mean of any average ranks
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double da = ra[i] - mean, db = rb[i] - mean;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  if (!(saa > 0.0) || !(sbb > 0.0)) return kNaN;
  return sab / std::sqrt(saa * sbb);
}

LensVarianceComparison compare_lens_variance(const Image& measured, const Image& predicted) {
  if (measured.width != predicted.width || measured.height != predicted.height)
    throw std::invalid_argument("compare_lens_variance: the maps differ in size");
  LensVarianceComparison c;
  std::vector<double> m, p;
  m.reserve(measured.pixel_count());
  p.reserve(measured.pixel_count());
  size_t conservative = 0;
  for (int y = 0; y < measured.height; ++y)
    for (int x = 0; x < measured.width; ++x) {
      const double mv = measured.at(x, y, 0), pv = predicted.at(x, y, 0);
      if (!std::isfinite(mv) || !std::isfinite(pv)) continue;
      m.push_back(mv);
      p.push_back(pv);
      if (pv >= mv) ++conservative;
    }
  c.pixels = m.size();
  c.spearman = spearman(m, p);
  c.conservative_fraction = c.pixels ? double(conservative) / double(c.pixels) : kNaN;
  return c;
}

OcclusionComparison compare_occlusion(const Image& truth, const Image& predicted) {
  if (truth.width != predicted.width || truth.height != predicted.height)
    throw std::invalid_argument("compare_occlusion: the maps differ in size");
  OcclusionComparison c;
  for (int y = 0; y < truth.height; ++y)
    for (int x = 0; x < truth.width; ++x) {
      const bool t = truth.at(x, y, 0) > 0.5f;
      const bool p = predicted.at(x, y, 0) > 0.0f;
      ++c.pixels;
      c.truth += t;
      c.predicted += p;
      c.true_positive += t && p;
    }
  c.recall = c.truth ? double(c.true_positive) / double(c.truth) : 1.0;
  c.precision = c.predicted ? double(c.true_positive) / double(c.predicted) : 1.0;
  return c;
}

}  // namespace fdof
