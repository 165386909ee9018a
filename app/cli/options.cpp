#include "app/cli/options.h"

#include <OpenEXR/OpenEXRConfig.h>
#include <embree3/rtcore_config.h>
#include <oneapi/tbb/version.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/method.h"

namespace fdof::cli {

bool ParsedArgs::has(const std::string& flag) const {
  for (const std::string& s : switches)
    if (s == flag) return true;
  return values.count(flag) > 0;
}

const std::string* ParsedArgs::value(const std::string& flag) const {
  auto it = values.find(flag);
  return it == values.end() ? nullptr : &it->second;
}

// "-o", "--spp" are flags; "-1", "-.5" are negative numbers.
static bool looks_like_flag(const std::string& arg) {
  return arg.size() > 1 && arg[0] == '-' && !std::isdigit((unsigned char)arg[1]) && arg[1] != '.';
}

std::string closest_name(const std::string& word, const std::vector<std::string>& names) {
  // Edits between two words, a swap of neighbours counting as one (optimal string alignment).
  const auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::vector<int>> d(a.size() + 1, std::vector<int>(b.size() + 1, 0));
    for (size_t i = 0; i <= a.size(); ++i) d[i][0] = int(i);
    for (size_t j = 0; j <= b.size(); ++j) d[0][j] = int(j);
    for (size_t i = 1; i <= a.size(); ++i)
      for (size_t j = 1; j <= b.size(); ++j) {
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
        if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    return d[a.size()][b.size()];
  };
  // Leading dashes are not letters of the name.
  const auto bare = [](const std::string& s) { return s.substr(std::min(s.find_first_not_of('-'), s.size())); };
  const std::string w = bare(word);
  if (w.size() > 64) return "";
  std::string best;
  int best_distance = std::max(1, std::min(2, int(w.size()) / 3)) + 1;
  bool tied = false;
  for (const std::string& name : names) {
    const int e = distance(w, bare(name));
    if (e < best_distance) {
      best = name;
      best_distance = e;
      tied = false;
    } else if (e == best_distance && !best.empty()) {
      tied = true;
    }
  }
  return tied ? "" : best;
}

ParsedArgs parse_flags(const std::string& command, const std::vector<std::string>& args,
                       const std::vector<FlagSpec>& flags) {
  ParsedArgs out;
  out.command = command;
  for (size_t i = 0; i < args.size(); ++i) {
    std::string arg = args[i];
    if (looks_like_flag(arg)) {
      std::string value;
      bool inline_value = false;
      if (const size_t eq = arg.find('='); arg.rfind("--", 0) == 0 && eq != std::string::npos) {
        value = arg.substr(eq + 1);
        arg = arg.substr(0, eq);
        inline_value = true;
      }
      if (arg == "-o") arg = "--outfile";
      if (arg == "-h") arg = "--help";
      const FlagSpec* spec = nullptr;
      for (const FlagSpec& f : flags)
        if (arg == f.name) spec = &f;
      if (!spec) {
        std::vector<std::string> names;
        for (const FlagSpec& f : flags) names.push_back(f.name);
        const std::string meant = closest_name(arg, names);
        throw InputError(arg, "", "unknown flag for 'fdof " + command + "' (" + (meant.empty() ? "" : "did you mean " + meant + "? ") +
                                      "see fdof " + command + " --help)");
      }
      if (!spec->value_name) {
        if (inline_value) throw InputError(arg, "", "takes no value");
        out.switches.push_back(arg);
        continue;
      }
      if (!inline_value) {
        const bool next_is_flag = i + 1 < args.size() && looks_like_flag(args[i + 1]);
        if (i + 1 >= args.size() || next_is_flag)
          throw InputError(arg, "", std::string("needs a value (") + spec->value_name + ")");
        value = args[++i];
      }
      // Given twice, one would be dropped without a word: which the user meant is theirs to say.
      if (const auto it = out.values.find(arg); it != out.values.end())
        throw InputError(arg, value, "is given twice (first " + it->second + ")");
      out.values[arg] = value;
    } else {
      out.positional.push_back(arg);
    }
  }
  return out;
}

// An integer written as a number ("1e6", "2.5e3", "64.0"): its value when it is exactly an
// integer, else nullopt. Hexadecimal, infinities and NaN are not integers here.
static std::optional<double> integral_number(const std::string& v) {
  if (v.empty() || v.find_first_of("xXnNiI") != std::string::npos) return std::nullopt;
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (*end != '\0' || !std::isfinite(d) || d != std::floor(d)) return std::nullopt;
  return d;
}

std::optional<int> get_int(const ParsedArgs& a, const std::string& flag, long min, long max) {
  const std::string* v = a.value(flag);
  if (!v) return std::nullopt;
  if (v->empty()) throw InputError(flag, "", "is empty: an integer is needed");
  errno = 0;
  char* end = nullptr;
  const long x = std::strtol(v->c_str(), &end, 10);
  if (!v->empty() && *end == '\0' && errno != ERANGE) {
    if (x < min || x > max)
      throw InputError(flag, *v, "must be between " + std::to_string(min) + " and " + std::to_string(max));
    return int(x);
  }
  // "1e6" means a million, as the README's examples write counts.
  const std::optional<double> d = integral_number(*v);
  if (!d) throw InputError(flag, *v, "is not an integer");
  if (*d < double(min) || *d > double(max))
    throw InputError(flag, *v, "is not an integer between " + std::to_string(min) + " and " + std::to_string(max));
  return int(*d);
}

std::optional<uint64_t> get_u64(const ParsedArgs& a, const std::string& flag) {
  const std::string* v = a.value(flag);
  if (!v) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  if (!v->empty() && (*v)[0] != '-') {
    const unsigned long long x = std::strtoull(v->c_str(), &end, 10);
    if (*end == '\0' && errno != ERANGE) return uint64_t(x);
  }
  // "2e6" primary rays, as docs/adaptive.md writes the ray budget; below 2^64.
  const std::optional<double> d = integral_number(*v);
  if (!d || *d < 0.0 || (*v)[0] == '-' || *d >= 18446744073709551616.0)
    throw InputError(flag, *v, "is not a non-negative integer below 2^64");
  return uint64_t(*d);
}

std::optional<double> get_double(const ParsedArgs& a, const std::string& flag) {
  const std::string* v = a.value(flag);
  if (!v) return std::nullopt;
  if (v->empty()) throw InputError(flag, "", "is empty: a number is needed");
  // Decimal only, as the integers: strtod would also read hexadecimal ("0x10" is 16).
  if (v->find_first_of("xX") != std::string::npos) throw InputError(flag, *v, "is not a decimal number");
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(v->c_str(), &end);
  if (*end != '\0') throw InputError(flag, *v, "is not a number");
  if (!std::isfinite(x)) throw InputError(flag, *v, "must be finite");
  // A value too small for a double reads as 0 (or a denormal): not what was written.
  if (errno == ERANGE && std::abs(x) < std::numeric_limits<double>::min())
    throw InputError(flag, *v, "is too small for a double's normal range (below 2.2e-308)");
  return x;
}

std::optional<glm::vec2> get_pair(const ParsedArgs& a, const std::string& flag) {
  const std::string* v = a.value(flag);
  if (!v) return std::nullopt;
  const size_t comma = v->find(',');
  if (comma == std::string::npos) throw InputError(flag, *v, "must be two numbers X,Y");
  char* end = nullptr;
  const std::string xs = v->substr(0, comma), ys = v->substr(comma + 1);
  const double x = std::strtod(xs.c_str(), &end);
  if (xs.empty() || *end != '\0') throw InputError(flag, *v, "must be two numbers X,Y");
  const double y = std::strtod(ys.c_str(), &end);
  if (ys.empty() || *end != '\0') throw InputError(flag, *v, "must be two numbers X,Y");
  if (!std::isfinite(x) || !std::isfinite(y)) throw InputError(flag, *v, "must be finite");
  return glm::vec2(float(x), float(y));
}

const std::vector<FlagSpec>& camera_flags() {
  static const std::vector<FlagSpec> flags = {
      {"--camera", "NAME|INDEX", "scene camera by name or index (default: the first; a framing camera if none)"},
      {"--width", "W", "image width in pixels (default 640; with --height alone, height x the camera's aspect ratio)"},
      {"--height", "H", "image height in pixels (default: width / the camera's aspect ratio, 4:3 where it has none)"},
      {"--focus", "D", "distance of the plane in focus along the view axis, metres (default: the scene camera's, else autofocus on the image centre)"},
      {"--focus-at", "X,Y", "focus on the surface seen at pixel (X,Y), (0,0) = top-left"},
      {"--fstop", "N", "f-number; aperture diameter A = F / N with F = 12 mm / tan(yfov/2) (default: the scene camera's, else 2.8)"},
      {"--aperture", "A", "aperture diameter in metres, overrides --fstop; 0 = pinhole"},
      {"--blades", "N", "aperture blades: 0 = disk (default), 3..64 = regular polygon"},
      {"--blade-rotation", "DEG", "rotation of the polygonal aperture, degrees (default 0)"},
  };
  return flags;
}

static std::vector<FlagSpec> with_camera(std::vector<FlagSpec> own) {
  std::vector<FlagSpec> all = camera_flags();
  all.insert(all.end(), own.begin(), own.end());
  all.push_back({"--help", nullptr, "print this help"});
  return all;
}

const std::vector<FlagSpec>& render_flags() {
  static const std::vector<FlagSpec> flags = [] {
    std::vector<FlagSpec> own = {
      {"--method", "NAME", "rendering method: stratified (default), adaptive-lens, blur or fourier (fdof --help describes them)"},
      {"--spp", "N", "stratified: samples per pixel, each a camera ray through its own lens point; blur: pinhole samples per pixel (default 64)"},
      {"--bounces", "N", "indirect bounces: 0 = direct light only, as in the paper's figures (default 1)"},
      {"--seed", "S", "seed of every random choice (default 0)"},
      {"--threads", "T", "worker threads, 0 = all cores (default 0); the image does not depend on it"},
      {"--outfile", "OUT.exr", "output OpenEXR file (also -o); required"},
      {"--png", nullptr, "also write a tone-mapped PNG preview beside the EXR"},
      {"--quiet", nullptr, "no progress bar, pass lines or summary (warnings, errors and the error against --reference still print)"},
      {"--stats", "FILE.json", "write timings, ray and sample counts as JSON"},
      {"--reference", "REF.exr", "report the error against this reference when the render ends"},
      {"--report", "FILE.csv", "log error against time at each progressive pass (needs --reference): method,seconds,primary_rays,relmse,rmse,psnr,ssim"},
      {"--time-budget", "S", "fourier, adaptive-lens: stop after the last progressive pass that fits in S seconds (analysis included; fourier sizes its last pass to the time left)"},
      {"--ray-budget", "N", "fourier, adaptive-lens: stop after the last progressive pass that fits in N primary rays (fourier sizes its last pass to the rays left)"},
      {"--no-refinement", nullptr, "fourier: no density floors where the samples show jumps the analysis did not predict (defocused highlights, edges between sparse samples), from the passes at E <= 0.1 on: the paper's method alone"},
      {"--equal-noise-error", nullptr, "fourier: every image sample's lens samples for its own measured noise at E (the same error in every pixel), not shared out over the image by Neyman's allocation (the same mean error for the fewest rays)"},
      {"--pilot-spp", "N", "adaptive-lens: pilot samples per pixel that estimate the lens variance (default 8)"},
      {"--max-spp", "N", "adaptive-lens: samples per pixel at most (default 4096)"},
      {"--max-blur-radius", "R", "blur: circles of confusion clamped to R pixels of radius, the gather's reach (default 64)"},
    };
    for (const FlagSpec& f : analysis_flags()) own.push_back(f);
    return with_camera(own);
  }();
  return flags;
}

const std::vector<FlagSpec>& analysis_flags() {
  static const std::vector<FlagSpec> flags = {
      {"--grid", "G", "one analysis ray per GxG pixels, 1..64 (default 4; the paper used 2..10)"},
      {"--max-image-spp", "Ns", "N_s: the density map's image samples per pixel at most (default 4); a fourier render at E places "
                                "0.05 / E times the map (density.Y), raised where the reconstruction's K neighbours would "
                                "reach too far, so more than N_s below E 0.05 (samples.Y: what it placed)"},
      {"--max-lens-spp", "Nl", "lens samples per image sample at most, N_l (default 256)"},
      {"--target-error", "E", "target relative standard error per pixel, 1e-06 to 1e+09; k = E^(-4/3) (default 0.05)"},
  };
  return flags;
}

AnalysisParams parse_analysis_params(const ParsedArgs& a) {
  AnalysisParams p;
  if (auto g = get_int(a, "--grid", 1, 64)) p.grid = *g;
  if (auto n = get_double(a, "--max-image-spp")) {
    if (!(*n > 0.0 && *n <= 1e6)) throw InputError("--max-image-spp", *a.value("--max-image-spp"), "must be in (0, 1e6] samples per pixel");
    p.max_image_spp = float(*n);
    p.min_image_spp = std::min(p.min_image_spp, p.max_image_spp);
  }
  if (auto n = get_int(a, "--max-lens-spp", 1, 1 << 24)) p.max_lens_spp = *n;
  if (auto e = get_double(a, "--target-error")) {
    // Checked as the float it is kept in: the renders take E in [1e-6, 1e9] (a smaller one would
    // take forever, a larger one places a sample or two), and a header records it as used.
    if (!(*e >= double(kMinTargetError) && *e <= double(kMaxTargetError)))
      throw InputError("--target-error", *a.value("--target-error"), "must be a relative error from 1e-06 to 1e+09");
    p.target_error = float(*e);
  }
  if (auto s = get_u64(a, "--seed")) p.seed = *s;
  if (auto t = get_int(a, "--threads", 0, 1024)) p.threads = *t;
  return p;
}

const std::vector<FlagSpec>& analyze_flags() {
  static const std::vector<FlagSpec> flags = [] {
    std::vector<FlagSpec> own = analysis_flags();
    own.push_back({"--seed", "S", "seed of the spectrum samples (default 0)"});
    own.push_back({"--threads", "T", "worker threads, 0 = all cores (default 0)"});
    own.push_back({"--outfile", "maps.exr", "output OpenEXR file of the maps (also -o); required"});
    own.push_back({"--png", nullptr, "also write a false-colour PNG per layer, with a legend in real units"});
    own.push_back({"--quiet", nullptr, "print nothing but warnings and errors"});
    own.push_back({"--stats", "FILE.json", "write the stages that ran, their seconds and the totals as JSON"});
    return with_camera(own);
  }();
  return flags;
}

AnalyzeOptions parse_analyze_options(const ParsedArgs& a) {
  AnalyzeOptions o;
  if (a.positional.size() != 1) throw InputError("fdof analyze", "", "needs exactly one SCENE file");
  o.scene = a.positional[0];
  if (const std::string* v = a.value("--outfile")) o.output = *v;
  if (o.output.empty()) throw InputError("--outfile", "", "an output file is required (-o maps.exr)");
  o.camera = parse_camera_settings(a);
  o.params = parse_analysis_params(a);
  o.png = a.has("--png");
  o.quiet = a.has("--quiet");
  if (const std::string* v = a.value("--stats")) o.stats_path = *v;
  return o;
}

const std::vector<FlagSpec>& info_flags() {
  static const std::vector<FlagSpec> flags = with_camera({});
  return flags;
}

CameraSettings parse_camera_settings(const ParsedArgs& a) {
  CameraSettings s;
  if (const std::string* v = a.value("--camera")) s.camera = *v;
  if (auto w = get_int(a, "--width", 1, 65536)) s.width = *w;
  if (auto h = get_int(a, "--height", 1, 65536)) s.height = *h;
  if (auto f = get_double(a, "--focus")) {
    if (!(*f > 0.0)) throw InputError("--focus", *a.value("--focus"), "must be a distance > 0 metres");
    // Checked here as typed: as a float, 1e-60 would be 0 and 1e39 infinite.
    if (*f < double(kMinFocusDistance) || *f > double(kMaxFocusDistance))
      throw InputError("--focus", *a.value("--focus"), "must be a distance > 0 metres, from 1.2e-38 to 3.4e38 (a float's normal range)");
    s.focus = float(*f);
  }
  if (auto p = get_pair(a, "--focus-at")) s.focus_at = *p;
  if (s.focus && s.focus_at) throw InputError("--focus-at", "", "give either --focus or --focus-at, not both");
  if (auto n = get_double(a, "--fstop")) {
    if (!(*n > 0.0) || !(float(*n) > 0.0f)) throw InputError("--fstop", *a.value("--fstop"), "must be a positive f-number");
    // As typed: as a float it would be infinite, and the message would say so.
    if (!std::isfinite(float(*n)))
      throw InputError("--fstop", *a.value("--fstop"), "must be a positive f-number below 3.4e38 (a float's range)");
    s.fstop = float(*n);
  }
  if (auto ap = get_double(a, "--aperture")) {
    if (*ap < 0.0) throw InputError("--aperture", *a.value("--aperture"), "must be a diameter >= 0 metres");
    if (float(*ap) > kMaxApertureDiameter)
      throw InputError("--aperture", *a.value("--aperture"), "must be a diameter >= 0 metres, at most 1e15 (the scene coordinates' limit)");
    s.aperture = float(*ap);
  }
  // One message for every count refused (get_int's "between 0 and 64" hid the gap at 1 and 2).
  std::optional<int> blades;
  try {
    blades = get_int(a, "--blades", 0, 64);
  } catch (const InputError&) {
    blades = -1;
  }
  if (blades) {
    if (*blades < 0 || *blades == 1 || *blades == 2) throw InputError("--blades", a.value("--blades") ? *a.value("--blades") : "", "must be 0 (a disk) or 3 to 64");
    s.blades = *blades;
  }
  if (auto r = get_double(a, "--blade-rotation")) {
    if (!std::isfinite(float(*r)))
      throw InputError("--blade-rotation", *a.value("--blade-rotation"), "must be finite degrees, below 3.4e38 (a float's range)");
    s.blade_rotation = float(*r);
  }
  return s;
}

RenderOptions parse_render_options(const ParsedArgs& a) {
  RenderOptions o;
  if (a.positional.size() != 1)
    throw InputError("fdof render", "", a.positional.empty() ? "needs a SCENE file" : "takes one SCENE file, got " + std::to_string(a.positional.size()));
  o.scene = a.positional[0];
  if (const std::string* v = a.value("--outfile")) o.output = *v;
  if (o.output.empty()) throw InputError("--outfile", "", "an output file is required (-o OUT.exr)");
  o.camera = parse_camera_settings(a);
  if (const std::string* v = a.value("--method")) o.method = *v;
  if (!method_from_name(o.method)) throw InputError("--method", o.method, "unknown method; available: " + method_names());
  o.analysis = parse_analysis_params(a);
  o.target_error_given = a.value("--target-error") != nullptr;
  if (auto t = get_double(a, "--time-budget")) {
    if (!(*t > 0.0 && std::isfinite(*t))) throw InputError("--time-budget", *a.value("--time-budget"), "must be a number of seconds > 0");
    o.time_budget = *t;
  }
  if (auto n = get_u64(a, "--ray-budget")) {
    if (*n == 0) throw InputError("--ray-budget", *a.value("--ray-budget"), "must be a number of primary rays > 0");
    o.ray_budget = *n;
  }
  const bool fourier = o.method == "fourier", adaptive = o.method == "adaptive-lens", blur = o.method == "blur";
  if (!fourier)
    for (const char* flag : {"--grid", "--max-image-spp", "--max-lens-spp"})
      if (a.value(flag)) throw InputError(flag, *a.value(flag), "applies to --method fourier only");
  if (!fourier && !adaptive)
    for (const char* flag : {"--time-budget", "--ray-budget", "--target-error"})
      if (a.value(flag)) throw InputError(flag, *a.value(flag), "applies to --method fourier and adaptive-lens only");
  if (!fourier && a.has("--no-refinement")) throw InputError("--no-refinement", "", "applies to --method fourier only");
  o.refinement = !a.has("--no-refinement");
  if (!fourier && a.has("--equal-noise-error")) throw InputError("--equal-noise-error", "", "applies to --method fourier only");
  o.neyman = !a.has("--equal-noise-error");
  if (!adaptive)
    for (const char* flag : {"--pilot-spp", "--max-spp"})
      if (a.value(flag)) throw InputError(flag, *a.value(flag), "applies to --method adaptive-lens only");
  if (!blur && a.value("--max-blur-radius"))
    throw InputError("--max-blur-radius", *a.value("--max-blur-radius"), "applies to --method blur only");
  if ((fourier || adaptive) && a.value("--spp"))
    throw InputError("--spp", *a.value("--spp"),
                     "applies to --method stratified and blur; " + o.method + " takes --target-error, --time-budget or --ray-budget");
  if (auto n = get_int(a, "--pilot-spp", 2, 1 << 16)) o.pilot_spp = *n;
  // At least the pilot's two samples per pixel, whose variance the pilot measures.
  if (auto n = get_int(a, "--max-spp", 2, 1 << 24)) o.max_spp = *n;
  // The pilot is part of every pixel's samples: one asked for must fit (the render capped it
  // without a word); the default one is made to fit.
  if (adaptive && o.pilot_spp > o.max_spp) {
    if (a.value("--pilot-spp"))
      throw InputError("--pilot-spp", *a.value("--pilot-spp"),
                       "the pilot's " + std::to_string(o.pilot_spp) + " samples per pixel must fit within --max-spp " +
                           std::to_string(o.max_spp));
    o.pilot_spp = o.max_spp;
  }
  if (auto n = get_int(a, "--max-blur-radius", 1, 4096)) o.max_blur_radius = *n;
  if (auto n = get_int(a, "--spp", 1, 1 << 24)) o.params.spp = *n;
  if (auto n = get_int(a, "--bounces", 0, 64)) o.params.bounces = *n;
  if (auto s = get_u64(a, "--seed")) o.params.seed = *s;
  if (auto t = get_int(a, "--threads", 0, 1024)) o.params.threads = *t;
  o.png = a.has("--png");
  o.quiet = a.has("--quiet");
  if (const std::string* v = a.value("--stats")) o.stats_path = *v;
  if (const std::string* v = a.value("--reference")) o.reference_path = *v;
  if (const std::string* v = a.value("--report")) o.report_path = *v;
  if (!o.report_path.empty() && o.reference_path.empty())
    throw InputError("--report", o.report_path, "needs --reference REF.exr to measure the error against");
  return o;
}

const std::vector<FlagSpec>& compare_flags() {
  static const std::vector<FlagSpec> flags = [] {
    std::vector<FlagSpec> own = {
        {"--methods", "LIST", "comma-separated methods to compare (default stratified,adaptive-lens,blur,fourier)"},
        {"--time-budget", "S", "seconds of render time per method, analysis and reconstruction included (default 5)"},
        {"--reference", "REF.exr", "measure against this image instead of a cached stratified reference"},
        {"--reference-spp", "N", "samples per pixel of the stratified reference (default 4096)"},
        {"--cache-dir", "DIR", "where references are cached (default $FDOF_CACHE_DIR, else $XDG_CACHE_HOME/fdof, else "
                               "~/.cache/fdof, else out/cache)"},
        {"--no-cache", nullptr, "render the reference without reading or writing the cache"},
        {"--bounces", "N", "indirect bounces of every method and the reference (default 0: direct light, as the paper's figures)"},
        {"--seed", "S", "seed of every method; the reference uses a stream derived from it (default 0)"},
        {"--threads", "T", "worker threads, 0 = all cores (default 0)"},
        {"--pilot-spp", "N", "adaptive-lens: pilot samples per pixel (default 8)"},
        {"--max-blur-radius", "R", "blur: circles of confusion clamped to R pixels of radius (default 64)"},
        {"--outfile", "DIR", "output directory (also -o); required"},
        {"--no-plots", nullptr, "do not draw the plots (scripts/plot_errors.sh, or $FDOF_PLOT_SCRIPT, with gnuplot)"},
        {"--quiet", nullptr, "print only where the reference came from, the summary's path, warnings and errors"},
    };
    for (const FlagSpec& f : analysis_flags())
      if (std::string(f.name) != "--target-error") own.push_back(f);
    return with_camera(own);
  }();
  return flags;
}

CompareOptions parse_compare_options(const ParsedArgs& a) {
  CompareOptions o;
  if (a.positional.size() != 1)
    throw InputError("fdof compare", "", a.positional.empty() ? "needs a SCENE file" : "takes one SCENE file, got " + std::to_string(a.positional.size()));
  o.scene = a.positional[0];
  if (const std::string* v = a.value("--outfile")) o.output_dir = *v;
  if (o.output_dir.empty()) throw InputError("--outfile", "", "an output directory is required (-o DIR)");
  o.camera = parse_camera_settings(a);
  if (const std::string* v = a.value("--methods")) {
    o.methods.clear();
    // Every entry between commas, the empty ones too (a trailing comma is a name left out).
    std::vector<std::string> names;
    for (size_t start = 0;;) {
      const size_t comma = v->find(',', start);
      names.push_back(v->substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    for (const std::string& name : names) {
      if (name.empty()) throw InputError("--methods", *v, "has an empty name in the list (two commas, or one at an end)");
      if (!method_from_name(name)) throw InputError("--methods", name, "unknown method; available: " + method_names());
      if (std::find(o.methods.begin(), o.methods.end(), name) != o.methods.end())
        throw InputError("--methods", name, "is listed twice");
      o.methods.push_back(name);
    }
    if (o.methods.empty()) throw InputError("--methods", *v, "names no method");
  }
  if (auto t = get_double(a, "--time-budget")) {
    if (!(*t > 0.0)) throw InputError("--time-budget", *a.value("--time-budget"), "must be a number of seconds > 0");
    o.time_budget = *t;
  }
  if (const std::string* v = a.value("--reference")) o.reference_path = *v;
  if (auto n = get_int(a, "--reference-spp", 1, 1 << 24)) o.reference_spp = *n;
  if (const std::string* v = a.value("--cache-dir")) o.cache_dir = *v;
  o.no_cache = a.has("--no-cache");
  if (auto n = get_int(a, "--bounces", 0, 64)) o.bounces = *n;
  if (auto s = get_u64(a, "--seed")) o.seed = *s;
  if (auto t = get_int(a, "--threads", 0, 1024)) o.threads = *t;
  if (auto n = get_int(a, "--pilot-spp", 2, 1 << 16)) o.pilot_spp = *n;
  if (auto n = get_int(a, "--max-blur-radius", 1, 4096)) o.max_blur_radius = *n;
  o.analysis = parse_analysis_params(a);
  o.quiet = a.has("--quiet");
  o.plots = !a.has("--no-plots");
  return o;
}

std::string command_help(const std::string& command, const std::string& synopsis, const std::vector<FlagSpec>& flags) {
  std::ostringstream out;
  out << "usage: fdof " << command << " " << synopsis << "\n\nflags:\n";
  for (const FlagSpec& f : flags) {
    std::string left = std::string("  ") + f.name + (f.value_name ? std::string(" ") + f.value_name : "");
    if (left.size() < 26) left.resize(26, ' ');
    else left += "\n" + std::string(26, ' ');
    out << left << f.help << "\n";
  }
  return out.str();
}

// The release, here rather than in the build files, so that every build of these sources (the
// fuzz targets' too) says the same.
constexpr const char* kVersion = "0.18.0";

std::string version_text() {
  // What the compiler was told to target (FDOF_ARCH_FLAGS in CMakeLists.txt).
#if defined(__x86_64__) && defined(__SSE4_2__) && defined(__POPCNT__)
  const char* arch = "x86-64-v2";
#elif defined(__x86_64__)
  const char* arch = "x86-64";
#elif defined(__aarch64__)
  const char* arch = "aarch64";
#else
  const char* arch = "other processor";
#endif
  return std::string("fdof ") + kVersion + " (" + arch + ")\nEmbree " + RTC_VERSION_STRING + ", OpenEXR " +
         OPENEXR_VERSION_STRING + ", oneTBB " + std::to_string(TBB_VERSION_MAJOR) + "." + std::to_string(TBB_VERSION_MINOR) + "\n";
}

std::string usage() {
  return "fdof: adaptive depth-of-field rendering driven by a frequency analysis of light\n"
         "(Soler et al., Fourier Depth of Field, ACM TOG 2009).\n\n"
         "usage: fdof COMMAND [flags]\n\n"
         "commands:\n"
         "  render SCENE -o OUT.exr   render a scene (glTF 2.0 .gltf/.glb or OBJ) to a multi-layer EXR\n"
         "  analyze SCENE -o MAPS.exr the Fourier analysis: depth, circle of confusion, bandwidth, densities\n"
         "  validate SCENE -o DIR     the analysis against measurement (the paper's Figs. 6 and 7, and occlusion)\n"
         "  compare SCENE -o DIR      every method's error against render time, as tables, plots and crops\n"
         "  info SCENE                counts, bounds, lights, cameras and the depth range seen by the camera\n\n"
         "methods (render --method NAME, compare --methods LIST):\n" +
         [] {
           std::string out;
           for (const MethodLabel& l : method_labels()) {
             std::string name = std::string("  ") + l.name;
             name.resize(16, ' ');
             out += name + l.description + "\n";
           }
           return out;
         }() +
         "\nfdof COMMAND --help lists a command's flags; fdof --version the release and its libraries. Exit codes: 0 success, 2 bad input, 1 internal error.\n";
}

}  // namespace fdof::cli
