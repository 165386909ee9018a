// libFuzzer target: OBJ + MTL through fdof's OBJ loader (load_obj_text, then finalize_scene).
// The bytes before the first NUL are the OBJ; the bytes after it, if there is a NUL, are the
// MTL served for every mtllib. No file is ever read (the folder is ""). Only InputError may
// escape the loader.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/loaders.h"
#include "fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fdof::set_warning_sink(&fdof::fuzz::drop_warning);
  const char* text = reinterpret_cast<const char*>(data);
  const void* nul = std::memchr(text, '\0', size);
  const size_t obj_size = nul ? size_t(static_cast<const char*>(nul) - text) : size;
  const std::string obj(text, obj_size);
  const std::string mtl = nul ? std::string(text + obj_size + 1, size - obj_size - 1) : std::string();
  try {
    fdof::Scene scene = fdof::load_obj_text("fuzz.obj", obj, nul ? &mtl : nullptr, "");
    fdof::finalize_scene(scene);
    fdof::fuzz::check_scene(scene);
  } catch (const fdof::InputError&) {
  }
  return 0;
}
