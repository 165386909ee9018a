// Wavefront OBJ + MTL via tinyobjloader. OBJ indexes positions, normals and texcoords
// separately; each distinct (v, vn, vt) corner becomes one vertex, so shared positions stay
// shared and generated normals come out smooth.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>
#include <string_view>
#include <tuple>
#include <unordered_map>

#include "core/error.h"
#include "core/loaders.h"

namespace fdof {
namespace {

struct Corner {
  int v, vn, vt;
  bool operator==(const Corner& o) const { return v == o.v && vn == o.vn && vt == o.vt; }
};

struct CornerHash {
  size_t operator()(const Corner& c) const {
    uint64_t h = uint64_t(uint32_t(c.v)) * 0x9E3779B97F4A7C15ull;
    h ^= (uint64_t(uint32_t(c.vn)) + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full;
    h ^= (uint64_t(uint32_t(c.vt)) + 0x85EBCA77C2B2AE63ull) * 0x165667B19E3779F9ull;
    return size_t(h ^ (h >> 29));
  }
};

// One output mesh (one per material) while it is being filled.
struct MeshBuilder {
  Mesh mesh;
  std::unordered_map<Corner, uint32_t, CornerHash> vertex_of;
  size_t corners_with_normal = 0;
  size_t corners_with_uv = 0;
  size_t corners = 0;
};

void forward_warnings(const std::string& path, const std::string& text) {
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '.')) line.pop_back();
    if (!line.empty()) warn(path + ": " + line);
    start = end + 1;
  }
}

std::string one_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  for (char& c : s) {
    if (c == '\n') c = ' ';
  }
  return s;
}

// MTL files are text a few kilobytes long; the cap only stops a hostile mtllib naming a huge file.
constexpr size_t kMaxMtlBytes = size_t(256) << 20;
// Textures: the largest encoded image decode_image_file_bytes is asked to look at.
constexpr size_t kMaxImageFileBytes = size_t(1) << 30;

// tinyobjloader's own reader opens whatever path mtllib names with an ifstream: a directory
// throws, /dev/zero or a FIFO never ends. This one reads regular files of bounded size only,
// relative to the OBJ's folder, or serves text held in memory.
class MaterialReader : public tinyobj::MaterialReader {
 public:
  MaterialReader(const std::string& obj_path, const std::string& folder, const std::string* text)
      : obj_path_(obj_path), folder_(folder), text_(text) {}

  bool operator()(const std::string& mat_id, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* mat_map, std::string* warn_text, std::string* err) override {
    std::string content;
    if (text_ != nullptr) {
      content = *text_;
    } else {
      std::string relative = mat_id;
      for (char& c : relative) {
        if (c == '\\') c = '/';
      }
      const std::string file = join_path(folder_, relative);
      std::vector<std::uint8_t> bytes;
      std::string why;
      if (mat_id.empty()) {
        why = "no file name";
      } else if (folder_.empty()) {
        why = "no folder to read it from";
      } else {
        read_input_file(file, kMaxMtlBytes, bytes, why);
      }
      if (!why.empty()) {
        if (warn_text) *warn_text += "mtllib '" + file + "': " + why + "\n";
        return false;
      }
      content.assign(bytes.begin(), bytes.end());
    }
    std::istringstream in(content);
    tinyobj::LoadMtl(mat_map, materials, &in, warn_text, err);
    return true;
  }

 private:
  std::string obj_path_;
  std::string folder_;
  const std::string* text_;
};

// tinyobjloader parses face indices into int without an overflow check, so an index such as
// 99999999999999999999 wraps to some in-range vertex and the face is drawn where it should not
// be. Such faces are blanked out of the text (the line count stays) before it sees them.
struct OverflowingFaces {
  int count = 0;
  int first_line = 0;  // 1-based
};
OverflowingFaces blank_overflowing_faces(std::string& text) {
  OverflowingFaces found;
  int line = 0;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++line;
    size_t i = start;
    while (i < end && (text[i] == ' ' || text[i] == '\t')) ++i;
    const bool face = i + 1 < end && (text[i] == 'f' || text[i] == 'l') && (text[i + 1] == ' ' || text[i + 1] == '\t');
    bool overflows = false;
    for (size_t j = i + 1; face && j < end && !overflows;) {
      if (text[j] < '0' || text[j] > '9') {
        ++j;
        continue;
      }
      size_t digits_end = j;
      while (digits_end < end && text[digits_end] >= '0' && text[digits_end] <= '9') ++digits_end;
      // Leading zeros aside, more than 10 digits or a value past INT_MAX does not fit an int.
      size_t first = j;
      while (first + 1 < digits_end && text[first] == '0') ++first;
      overflows = digits_end - first > 10 ||
                  (digits_end - first == 10 && text.compare(first, 10, "2147483647") > 0);
      j = digits_end;
    }
    if (overflows) {
      if (found.count++ == 0) found.first_line = line;
      std::fill(text.begin() + ptrdiff_t(start), text.begin() + ptrdiff_t(end), ' ');
    }
    start = end + 1;
  }
  return found;
}

// Whether `token` is a decimal number as OBJ writes them: [+-] digits [. digits] [e [+-] digits],
// or with the digits after the point only (".5").
bool is_obj_number(std::string_view token) {
  size_t i = 0;
  const auto digits = [&] {
    const size_t from = i;
    while (i < token.size() && token[i] >= '0' && token[i] <= '9') ++i;
    return i > from;
  };
  if (i < token.size() && (token[i] == '+' || token[i] == '-')) ++i;
  bool mantissa = digits();
  if (i < token.size() && token[i] == '.') {
    ++i;
    mantissa = digits() || mantissa;
  }
  if (!mantissa) return false;
  if (i < token.size() && (token[i] == 'e' || token[i] == 'E')) {
    ++i;
    if (i < token.size() && (token[i] == '+' || token[i] == '-')) ++i;
    if (!digits()) return false;
  }
  return i == token.size();
}

// The numbers of vertex, normal and uv lines that are not numbers: tinyobjloader reads "nan",
// "inf" and "12abc" as 0, 0 and 12 without a word. Each is rewritten as 1e999, which it reads as
// infinite, so that the loader's own checks drop the triangles of such a vertex and replace such
// a normal or uv, with their warnings.
struct BadNumbers {
  int count = 0, first_line = 0;
  std::string first;
};
BadNumbers mark_bad_vertex_numbers(std::string& text) {
  BadNumbers found;
  std::string out;
  int line = 0;
  size_t copied = 0;  // text before this is in `out` (only once a number is rewritten)
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++line;
    // The line's comment, searched for within the line (through the whole text, each line's
    // search was quadratic in the file's size).
    const void* hash = std::memchr(text.data() + start, '#', end - start);
    const size_t stop = hash ? size_t(static_cast<const char*>(hash) - text.data()) : end;
    size_t i = start;
    const auto token = [&] {
      while (i < stop && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) ++i;
      const size_t from = i;
      while (i < stop && text[i] != ' ' && text[i] != '\t' && text[i] != '\r') ++i;
      return std::pair<size_t, size_t>(from, i);
    };
    const auto [k0, k1] = token();
    const std::string_view keyword(text.data() + k0, k1 - k0);
    if (keyword == "v" || keyword == "vn" || keyword == "vt" || keyword == "vp") {
      for (auto [t0, t1] = token(); t1 > t0; std::tie(t0, t1) = token()) {
        if (is_obj_number(std::string_view(text.data() + t0, t1 - t0))) continue;
        if (found.count++ == 0) {
          found.first_line = line;
          found.first = text.substr(t0, t1 - t0);
        }
        out.append(text, copied, t0 - copied);
        out += "1e999";
        copied = t1;
      }
    }
    start = end + 1;
  }
  if (found.count > 0) {
    out.append(text, copied, std::string::npos);
    text = std::move(out);
  }
  return found;
}

class ObjReader {
 public:
  // folder: where mtllib and map_Kd paths resolve; "" = read no file at all.
  ObjReader(const std::string& path, const std::string& folder, Scene& scene) : path_(path), folder_(folder), scene_(scene) {}

  // `mtl_text`: served for every mtllib instead of reading files (nullptr: read them).
  void read(std::string obj_text, const std::string* mtl_text) {
    const BadNumbers bad = mark_bad_vertex_numbers(obj_text);
    if (bad.count > 0)
      warn(path_ + ": " + (bad.count == 1 ? std::string("a coordinate that is not a number")
                                          : std::to_string(bad.count) + " coordinates that are not numbers") +
           " ('" + bad.first + "' on line " + std::to_string(bad.first_line) +
           ") read as infinite: a vertex's triangles are dropped, a normal or uv replaced");
    const OverflowingFaces overflowing = blank_overflowing_faces(obj_text);
    if (overflowing.count > 0)
      warn(path_ + ": skipped " + std::to_string(overflowing.count) + " faces with an index too large for a " +
           "32-bit integer (the first on line " + std::to_string(overflowing.first_line) + ")");
    std::istringstream obj(obj_text);
    MaterialReader materials(path_, folder_, mtl_text);
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> mats;
    std::string warn_text, err;
    bool ok = false;
    try {
      ok = tinyobj::LoadObj(&attrib, &shapes, &mats, &warn_text, &err, &obj, &materials, /*triangulate=*/true,
                            /*default_vcols_fallback=*/false);
    } catch (const std::exception& e) {
      throw InputError(path_, "", std::string("malformed OBJ (") + e.what() + ")");
    }
    forward_warnings(path_, warn_text);
    if (!ok) throw InputError(path_, "", err.empty() ? "malformed OBJ" : one_line(err));
    if (!err.empty()) forward_warnings(path_, err);

    read_materials(mats);
    read_faces(attrib, shapes);
  }

 private:
  void read_materials(const std::vector<tinyobj::material_t>& materials) {
    for (const tinyobj::material_t& mt : materials) {
      Material m;
      m.name = mt.name;
      m.model = MaterialModel::specular_glossy;
      m.base_color = glm::vec3(mt.diffuse[0], mt.diffuse[1], mt.diffuse[2]);
      m.specular_color = glm::vec3(mt.specular[0], mt.specular[1], mt.specular[2]);
      m.phong_exponent = mt.shininess;
      m.emissive_factor = glm::vec3(mt.emission[0], mt.emission[1], mt.emission[2]);
      m.metallic = 0.0f;
      m.roughness = 1.0f;
      if (!mt.diffuse_texname.empty()) {
        m.base_color_texture = texture_for(mt.diffuse_texname, mt.name);
        // tinyobjloader reports an absent Kd as 0; with a map_Kd, a black factor would hide the
        // texture entirely, so the texture is taken as the colour (Kd 1), as MTL readers do.
        if (m.base_color == glm::vec3(0.0f)) m.base_color = glm::vec3(1.0f);
      }
      scene_.materials.push_back(std::move(m));
    }
  }

  int texture_for(const std::string& name, const std::string& material) {
    std::string relative = name;
    for (char& c : relative) {
      if (c == '\\') c = '/';  // MTL files written on Windows
    }
    // The MTL is found next to the OBJ (the search path), so its relative paths resolve there.
    const std::string file = join_path(folder_, relative);
    const auto cached = texture_of_file_.find(file);
    if (cached != texture_of_file_.end()) return cached->second;

    Texture texture;
    std::string why;
    std::vector<std::uint8_t> bytes;
    bool ok = false;
    if (folder_.empty()) {
      why = "no folder to read it from";
    } else if (!read_input_file(file, kMaxImageFileBytes, bytes, why)) {
      // why says what is wrong with the file
    } else if (bytes.empty()) {
      why = "the file is empty";
    } else {
      ok = decode_image_file_bytes(file, bytes.data(), bytes.size(), /*srgb=*/true, texture, why);
    }
    if (!ok) {
      warn(path_ + ": material '" + material + "': map_Kd '" + file + "': " + why + "; using a fallback texture");
      texture = make_fallback_texture(file);
    }
    texture.name = file;
    const int index = int(scene_.textures.size());
    scene_.textures.push_back(std::move(texture));
    texture_of_file_.emplace(file, index);
    return index;
  }

  int material_slot(int material_id) {
    if (material_id >= 0 && size_t(material_id) < scene_.materials.size()) return material_id;
    if (default_material_ < 0) {
      default_material_ = int(scene_.materials.size());
      scene_.materials.push_back(make_default_material());
    }
    return default_material_;
  }

  void read_faces(const tinyobj::attrib_t& attrib, const std::vector<tinyobj::shape_t>& shapes) {
    const int nv = int(std::min<size_t>(attrib.vertices.size() / 3, size_t(INT32_MAX)));
    const int nn = int(std::min<size_t>(attrib.normals.size() / 3, size_t(INT32_MAX)));
    const int nt = int(std::min<size_t>(attrib.texcoords.size() / 2, size_t(INT32_MAX)));
    const float nan = std::numeric_limits<float>::quiet_NaN();

    std::map<int, size_t> builder_of_material;  // ordered: meshes come out in material order
    std::vector<MeshBuilder> builders;
    size_t bad_faces = 0;
    std::vector<uint32_t> corner_vertex;

    for (const tinyobj::shape_t& shape : shapes) {
      const tinyobj::mesh_t& m = shape.mesh;
      size_t offset = 0;
      for (size_t f = 0; f < m.num_face_vertices.size(); ++f) {
        const size_t count = m.num_face_vertices[f];
        if (offset + count > m.indices.size()) break;  // inconsistent tinyobj output: stop safely
        const tinyobj::index_t* face = &m.indices[offset];
        offset += count;
        bool valid = count >= 3;
        for (size_t k = 0; k < count && valid; ++k) {
          const tinyobj::index_t& c = face[k];
          valid = c.vertex_index >= 0 && c.vertex_index < nv && c.normal_index >= -1 && c.normal_index < nn &&
                  c.texcoord_index >= -1 && c.texcoord_index < nt;
        }
        if (!valid) {
          ++bad_faces;
          continue;
        }
        const int material_id = f < m.material_ids.size() ? m.material_ids[f] : -1;
        const int slot = material_slot(material_id);
        auto [it, inserted] = builder_of_material.try_emplace(slot, builders.size());
        if (inserted) {
          builders.emplace_back();
          builders.back().mesh.material = slot;
          builders.back().mesh.name = scene_.materials[size_t(slot)].name;
        }
        MeshBuilder& b = builders[it->second];

        corner_vertex.resize(count);
        for (size_t k = 0; k < count; ++k) {
          const tinyobj::index_t& c = face[k];
          const Corner key{c.vertex_index, c.normal_index, c.texcoord_index};
          ++b.corners;
          if (key.vn >= 0) ++b.corners_with_normal;
          if (key.vt >= 0) ++b.corners_with_uv;
          auto [vit, fresh] = b.vertex_of.try_emplace(key, uint32_t(b.mesh.positions.size()));
          if (fresh) {
            const size_t v = size_t(key.v) * 3;
            b.mesh.positions.emplace_back(attrib.vertices[v], attrib.vertices[v + 1], attrib.vertices[v + 2]);
            if (key.vn >= 0) {
              const size_t n = size_t(key.vn) * 3;
              b.mesh.normals.emplace_back(attrib.normals[n], attrib.normals[n + 1], attrib.normals[n + 2]);
            } else {
              b.mesh.normals.emplace_back(nan);  // no normal: generated by finalize_scene
            }
            if (key.vt >= 0) {
              const size_t t = size_t(key.vt) * 2;
              // OBJ's v runs bottom-up, the glTF convention used everywhere here top-down.
              b.mesh.uvs.emplace_back(attrib.texcoords[t], 1.0f - attrib.texcoords[t + 1]);
            } else {
              b.mesh.uvs.emplace_back(nan);
            }
          }
          corner_vertex[k] = vit->second;
        }
        for (size_t k = 1; k + 1 < count; ++k) b.mesh.triangles.emplace_back(corner_vertex[0], corner_vertex[k], corner_vertex[k + 1]);
      }
    }
    if (bad_faces > 0) {
      warn(path_ + ": skipped " + std::to_string(bad_faces) + " faces with vertex, normal or texcoord indices out of range");
    }

    for (MeshBuilder& b : builders) {
      // All or nothing per mesh: no normals at all means "generate"; a few missing ones
      // stay NaN and finalize_scene repairs them with a warning. Same for uvs.
      if (b.corners_with_normal == 0) b.mesh.normals.clear();
      if (b.corners_with_uv == 0) b.mesh.uvs.clear();
      scene_.meshes.push_back(std::move(b.mesh));
    }
  }

  const std::string& path_;
  std::string folder_;
  Scene& scene_;
  int default_material_ = -1;
  std::map<std::string, int> texture_of_file_;
};

}  // namespace

Scene load_obj(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, "", "no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "not a regular file");
  std::vector<std::uint8_t> bytes;
  std::string why;
  if (!read_input_file(path, kMaxInputFileBytes, bytes, why)) throw InputError(path, "", why);
  const std::string folder = parent_folder(path);
  Scene scene;
  scene.path = path;
  ObjReader(path, folder.empty() ? "." : folder, scene).read(std::string(bytes.begin(), bytes.end()), nullptr);
  return scene;
}

Scene load_obj_text(const std::string& name, const std::string& obj_text, const std::string* mtl_text,
                    const std::string& folder) {
  Scene scene;
  scene.path = name;
  ObjReader(name, folder, scene).read(obj_text, mtl_text);
  return scene;
}

}  // namespace fdof
