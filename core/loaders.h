// Internal to the scene loaders (texture.cpp, scene.cpp, load_gltf.cpp, load_obj.cpp):
// the format readers and the pieces they share. The rest of fdof uses core/scene.h only.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/scene.h"
#include "core/texture.h"

namespace fdof {

// Raw readers: fill meshes, materials, textures, lights and cameras, but do not run
// finalize_scene (load_scene does). Throw InputError naming the file.
Scene load_gltf(const std::string& path);
Scene load_obj(const std::string& path);

// The same readers on bytes already in memory, for fuzzing and tests: `name` stands for the
// file in messages, `folder` is where relative URIs (buffers, images, mtllib, map_Kd) resolve
// ("" = nothing external can be read). load_gltf_bytes reads a GLB when `binary`, else glTF
// JSON. load_obj_text serves `mtl_text` for every mtllib when it is given, else reads the
// mtllib files from `folder`. Like the file readers, they do not run finalize_scene.
Scene load_gltf_bytes(const std::string& name, const std::uint8_t* bytes, std::size_t size_bytes, bool binary,
                      const std::string& folder);
Scene load_obj_text(const std::string& name, const std::string& obj_text, const std::string* mtl_text,
                    const std::string& folder);

// Largest file any loader reads into memory: glTF/GLB caps its buffers at 4 GiB anyway, and
// a hostile file must not make us read a device (/dev/zero) or a pipe without end.
constexpr std::size_t kMaxInputFileBytes = (std::size_t(1) << 32) - 1;

// Reads a whole regular file of at most `max_bytes`. On failure returns false and sets `why`
// (no such file, not a regular file, too large, read error).
bool read_input_file(const std::string& path, std::size_t max_bytes, std::vector<std::uint8_t>& out, std::string& why);

// The material used where a file names none: grey 0.8 Lambertian, named "default".
Material make_default_material();

// Decoded image rows (row 0 = top of the image), `components` 1..4 (grey, grey+alpha,
// RGB, RGBA), `bits_per_channel` 8 or 16, tightly packed. srgb: RGB are sRGB-encoded and
// decoded here; alpha is always linear. Missing channels: grey -> RGB, alpha = 1.
// Returns false (texture untouched) when the description is invalid.
bool texture_from_pixels(const std::string& name, int width_px, int height_px, int components,
                         int bits_per_channel, const std::uint8_t* pixels, std::size_t pixels_bytes,
                         bool srgb, Texture& texture);

// Decodes an encoded image (PNG, JPEG, ... anything stb_image reads) into `texture`.
// On failure returns false and sets `why`.
bool decode_image_file_bytes(const std::string& name, const std::uint8_t* bytes, std::size_t size_bytes,
                             bool srgb, Texture& texture, std::string& why);

// Folder of a file path ("" for a bare file name) and joining a relative path onto it.
std::string parent_folder(const std::string& path);
std::string join_path(const std::string& folder, const std::string& relative);

}  // namespace fdof
