#include "core/reference_cache.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/exr_io.h"
#include "core/sampling.h"

namespace fdof {
namespace fs = std::filesystem;
namespace {

struct Fnv1a {
  uint64_t h = 0xcbf29ce484222325ULL;
  void add(const char* p, size_t n) {
    for (size_t i = 0; i < n; ++i) {
      h ^= uint64_t(uint8_t(p[i]));
      h *= 0x100000001b3ULL;
    }
  }
  void add(const std::string& s) {
    add(s.data(), s.size());
    add("\0", 1);  // so that ("ab", "c") and ("a", "bc") differ
  }
};

std::string hex64(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", (unsigned long long)v);
  return buf;
}

bool read_bytes(const fs::path& path, std::string& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return !in.bad();
}

// Tokens of a text (or of a binary's JSON chunk) split at whitespace, quotes and the
// characters that separate JSON and OBJ fields, that name a regular file under `dir`.
std::vector<fs::path> named_files(const std::string& bytes, const fs::path& dir) {
  std::vector<fs::path> out;
  std::set<std::string> seen;
  std::string token;
  auto flush = [&] {
    if (!token.empty() && token.size() < 512 && token.find("data:") != 0 && seen.insert(token).second) {
      std::error_code ec;
      const fs::path p = dir / token;
      if (fs::is_regular_file(p, ec)) out.push_back(p);
    }
    token.clear();
  };
  for (char c : bytes) {
    if (c == '"' || c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == '\0' || c == '{' ||
        c == '}' || c == '[' || c == ']')
      flush();
    else
      token += c;
  }
  flush();
  return out;
}

std::string float_text(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%a", double(v));
  return buf;
}

}  // namespace

uint64_t reference_render_seed(uint64_t seed) { return hash_keys(seed, 0x7265666572656e63ULL); }

std::string scene_content_hash(const std::string& scene_path) {
  std::string bytes;
  if (!read_bytes(scene_path, bytes)) throw InputError(scene_path, "", "cannot read the scene file");
  Fnv1a h;
  h.add(bytes);
  const fs::path dir = fs::path(scene_path).parent_path();
  // One level of indirection more: an OBJ's material library names its textures.
  std::vector<fs::path> files = named_files(bytes, dir);
  std::set<fs::path> done;
  for (size_t i = 0; i < files.size(); ++i) {
    if (!done.insert(files[i]).second) continue;
    std::string content;
    if (!read_bytes(files[i], content)) continue;
    h.add(fs::relative(files[i], dir).generic_string());
    h.add(content);
    const std::string ext = files[i].extension().string();
    if (ext == ".mtl" || ext == ".MTL")
      for (const fs::path& p : named_files(content, files[i].parent_path())) files.push_back(p);
  }
  return hex64(h.h);
}

std::string reference_key_text(const std::string& scene_hash, const Camera& c, const ReferenceSettings& s) {
  std::ostringstream out;
  out << "version " << kReferenceCacheVersion << "\n"
      << "scene " << scene_hash << "\n"
      << "size " << c.width << "x" << c.height << "\n"
      << "origin " << float_text(c.origin.x) << " " << float_text(c.origin.y) << " " << float_text(c.origin.z) << "\n"
      << "rotation";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out << " " << float_text(c.rotation[i][j]);
  out << "\n"
      << "yfov " << float_text(c.yfov) << " tan_half " << float_text(c.tan_half_x) << " " << float_text(c.tan_half_y) << "\n"
      << "focus " << float_text(c.focus_distance) << " aperture_radius " << float_text(c.aperture_radius) << "\n"
      << "blades " << c.blades << " rotation " << float_text(c.blade_rotation) << " znear " << float_text(c.znear) << "\n"
      << "spp " << s.spp << " bounces " << s.bounces << " seed " << s.seed << "\n";
  return out.str();
}

std::string reference_key(const std::string& key_text) {
  Fnv1a h;
  h.add(key_text);
  return hex64(h.h);
}

std::string default_reference_cache_dir() {
  if (const char* d = std::getenv("FDOF_CACHE_DIR"); d && *d) return d;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return (fs::path(d) / "fdof").string();
  if (const char* d = std::getenv("HOME"); d && *d) return (fs::path(d) / ".cache" / "fdof").string();
  return "out/cache";
}

Reference cached_reference(const SceneContext& context, const std::string& scene_path, const Camera& camera,
                           const ReferenceSettings& settings, const std::string& cache_dir, const ProgressFn& progress) {
  const std::string text = reference_key_text(scene_content_hash(scene_path), camera, settings);
  Reference ref;
  ref.key = reference_key(text);
  if (!cache_dir.empty()) ref.path = (fs::path(cache_dir) / ("reference-" + ref.key + ".exr")).string();

  std::error_code ec;
  if (!ref.path.empty() && fs::is_regular_file(ref.path, ec)) {
    try {
      const ExrFile file = read_exr(ref.path);
      const auto key = file.attributes.find("referenceKey");
      const ExrChannel *r = file.find("R"), *g = file.find("G"), *b = file.find("B");
      if (key != file.attributes.end() && std::holds_alternative<std::string>(key->second) &&
          std::get<std::string>(key->second) == text && r && g && b && file.width == camera.width &&
          file.height == camera.height) {
        ref.rgb = Image(file.width, file.height, 3);
        for (size_t p = 0; p < ref.rgb.pixel_count(); ++p) {
          ref.rgb.pixels[p * 3 + 0] = r->values[p];
          ref.rgb.pixels[p * 3 + 1] = g->values[p];
          ref.rgb.pixels[p * 3 + 2] = b->values[p];
        }
        if (auto it = file.attributes.find("renderTimeSeconds"); it != file.attributes.end() && std::holds_alternative<double>(it->second))
          ref.render_seconds = std::get<double>(it->second);
        if (auto it = file.attributes.find("primaryRays"); it != file.attributes.end() && std::holds_alternative<double>(it->second))
          ref.primary_rays = uint64_t(std::get<double>(it->second));
        ref.reused = true;
        return ref;
      }
      warn("reference cache " + ref.path + " holds another setting; rendering it again");
    } catch (const std::exception& e) {
      warn("reference cache " + ref.path + " cannot be read (" + e.what() + "); rendering it again");
    }
  }

  // The folder made before the render: one that cannot be made is known before that work, which
  // then goes uncached rather than lost.
  if (!ref.path.empty()) fs::create_directories(cache_dir, ec);
  if (!ref.path.empty() && (ec || !fs::is_directory(cache_dir, ec))) {
    warn("the reference cache folder " + cache_dir + " cannot be made (" + (ec ? ec.message() : "not a folder") +
         "); the reference will not be cached");
    ref.path.clear();
  }
  RenderParams p;
  p.width = camera.width;
  p.height = camera.height;
  p.spp = settings.spp;
  p.bounces = settings.bounces;
  p.seed = reference_render_seed(settings.seed);
  p.threads = settings.threads;
  const RenderResult r = render_stratified(context, camera, p, progress);
  ref.rgb = Image(camera.width, camera.height, 3);
  for (size_t i = 0; i < ref.rgb.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) ref.rgb.pixels[i * 3 + c] = r.beauty.pixels[i * r.beauty.channels + c];
  ref.render_seconds = r.stats.total_seconds;
  ref.primary_rays = r.stats.rays.camera;
  if (!ref.path.empty()) {
    ExrFile file;
    file.width = camera.width;
    file.height = camera.height;
    file.add_image(ref.rgb, {"R", "G", "B"});
    file.attributes["referenceKey"] = text;
    file.attributes["method"] = std::string("stratified");
    file.attributes["spp"] = settings.spp;
    file.attributes["bounces"] = settings.bounces;
    file.attributes["renderTimeSeconds"] = ref.render_seconds;
    file.attributes["primaryRays"] = double(ref.primary_rays);
    file.attributes["scene"] = scene_path;
    write_exr(ref.path, file);  // atomic: a temporary file renamed into place
  }
  return ref;
}

}  // namespace fdof
