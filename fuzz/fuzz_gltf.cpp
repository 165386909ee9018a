// libFuzzer target: the input bytes as a .gltf (JSON) and as a .glb, through the loader the
// renderer uses (load_gltf_bytes, then finalize_scene as load_scene runs it). No file outside
// the input is ever read (the folder is ""). Only InputError may escape the loader.
#include <cstddef>
#include <cstdint>

#include "core/loaders.h"
#include "fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fdof::set_warning_sink(&fdof::fuzz::drop_warning);
  for (const bool binary : {false, true}) {
    try {
      fdof::Scene scene = fdof::load_gltf_bytes(binary ? "fuzz.glb" : "fuzz.gltf", data, size, binary, "");
      fdof::finalize_scene(scene);
      fdof::fuzz::check_scene(scene);
    } catch (const fdof::InputError&) {
      // the expected answer to a bad file
    }
  }
  return 0;
}
