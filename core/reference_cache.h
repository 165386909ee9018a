// Reference images for error measurements: a stratified render at a high sample count, kept on
// disk under a key of everything that changes it (the scene's bytes and those of the files it
// names, the resolved camera, the sample count, bounces and seed), so that comparisons of the
// same setting render it once.
#pragma once
#include <cstdint>
#include <string>

#include "core/camera.h"
#include "core/image.h"
#include "core/integrator.h"
#include "core/render.h"

namespace fdof {

// Bump when the renderer's output changes, so that old references miss.
constexpr int kReferenceCacheVersion = 1;

struct ReferenceSettings {
  int spp = 4096;     // stratified samples per pixel
  int bounces = 0;    // indirect bounces
  uint64_t seed = 0;  // the comparison's seed; the reference draws from a stream derived from it
  int threads = 0;    // 0 = all cores (not part of the key: the image does not depend on it)
};

// The seed the reference renders with: distinct from `seed`, so that a method run with `seed`
// shares no random numbers with its reference.
uint64_t reference_render_seed(uint64_t seed);

// 64-bit FNV-1a of the scene file's bytes and of every file beside it that it names (glTF
// buffers and images, OBJ material libraries and their textures), as 16 hex digits.
// Throws InputError(path, "", why) if the scene file cannot be read.
std::string scene_content_hash(const std::string& scene_path);

// The text the key hashes (one "name value" per line) and the key itself (16 hex digits).
std::string reference_key_text(const std::string& scene_hash, const Camera& camera, const ReferenceSettings& settings);
std::string reference_key(const std::string& key_text);

// $FDOF_CACHE_DIR, else $XDG_CACHE_HOME/fdof, else $HOME/.cache/fdof, else out/cache.
std::string default_reference_cache_dir();

struct Reference {
  Image rgb;                 // linear RGB
  std::string path;          // the cache file (empty when no cache was used)
  std::string key;
  bool reused = false;       // read from the cache rather than rendered
  double render_seconds = 0; // of the render that made it (read back from the file when reused)
  uint64_t primary_rays = 0;
};

// The cached reference if `cache_dir` holds one for this key (its stored key text must match),
// else renders it and writes it there atomically (reference-KEY.exr). An empty cache_dir renders
// without caching, as does one that cannot be made (with a warning, before the render; the
// Reference's path is then empty). A cache file that cannot be read is rendered again, with a
// warning.
Reference cached_reference(const SceneContext& context, const std::string& scene_path, const Camera& camera,
                           const ReferenceSettings& settings, const std::string& cache_dir,
                           const ProgressFn& progress = {});

}  // namespace fdof
