// glTF 2.0 (.gltf, .glb) via tinygltf 2.7. tinygltf parses the JSON and the buffers; every
// accessor is read here with its bounds checked, because tinygltf leaves that to the caller.
#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <thread>
#include <tuple>

#include <glm/gtc/quaternion.hpp>

#include "core/error.h"
#include "core/loaders.h"

namespace fdof {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Far beyond any real scene, and small enough that uint32 vertex indices and size_t byte
// arithmetic cannot overflow.
constexpr size_t kMaxAccessorCount = size_t(1) << 30;
// Vertices, and indices, over every mesh instance of the scene: 2^26 vertices are already
// 2 GiB of positions, normals and uvs, far beyond any scene this renderer is meant for.
constexpr size_t kMaxSceneElements = size_t(1) << 26;

std::string accessor_item(int index) { return "accessors[" + std::to_string(index) + "]"; }

int component_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;  // INT and DOUBLE are not glTF 2.0 accessor component types
  }
}

int component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown";
  }
}

// A validated view of an accessor's elements: element i starts at data + i * stride and
// all of its bytes lie inside the buffer.
struct AccessorView {
  const unsigned char* data = nullptr;
  size_t count = 0;
  size_t stride = 0;
  int component_type = 0;
  int components = 0;
  bool normalized = false;
};

AccessorView view_accessor(const tinygltf::Model& model, int index, const std::string& path) {
  const std::string item = accessor_item(index);
  if (index < 0 || size_t(index) >= model.accessors.size()) {
    throw InputError(path, item, "does not exist (the file has " + std::to_string(model.accessors.size()) + " accessors)");
  }
  const tinygltf::Accessor& a = model.accessors[size_t(index)];
  if (a.sparse.isSparse) throw InputError(path, item, "sparse accessors are not supported");
  const int csize = component_size(a.componentType);
  if (csize == 0) throw InputError(path, item, "invalid componentType " + std::to_string(a.componentType));
  const int ncomp = component_count(a.type);
  if (ncomp == 0) throw InputError(path, item, "invalid type " + std::to_string(a.type));
  if (a.count > kMaxAccessorCount) {
    throw InputError(path, item, "count " + std::to_string(a.count) + " exceeds the limit of " +
                                     std::to_string(kMaxAccessorCount) + " elements");
  }
  if (a.bufferView < 0 || size_t(a.bufferView) >= model.bufferViews.size()) {
    throw InputError(path, item, "has no valid bufferView (" + std::to_string(a.bufferView) + ")");
  }
  const tinygltf::BufferView& bv = model.bufferViews[size_t(a.bufferView)];
  const std::string bv_name = "bufferViews[" + std::to_string(a.bufferView) + "]";
  if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size()) {
    throw InputError(path, item, bv_name + " refers to a missing buffer " + std::to_string(bv.buffer));
  }
  const tinygltf::Buffer& buffer = model.buffers[size_t(bv.buffer)];
  const size_t buffer_size = buffer.data.size();
  if (bv.byteOffset > buffer_size || bv.byteLength > buffer_size - bv.byteOffset) {
    throw InputError(path, item, bv_name + " (offset " + std::to_string(bv.byteOffset) + ", length " +
                                     std::to_string(bv.byteLength) + ") lies outside buffers[" +
                                     std::to_string(bv.buffer) + "] of " + std::to_string(buffer_size) + " bytes");
  }
  const size_t element = size_t(csize) * size_t(ncomp);
  size_t stride = element;
  if (bv.byteStride != 0) {
    if (bv.byteStride < element || bv.byteStride > 252 || bv.byteStride % size_t(csize) != 0) {
      throw InputError(path, item, bv_name + " byteStride " + std::to_string(bv.byteStride) +
                                       " is invalid for elements of " + std::to_string(element) + " bytes");
    }
    stride = bv.byteStride;
  }
  AccessorView view;
  view.count = a.count;
  view.stride = stride;
  view.component_type = a.componentType;
  view.components = ncomp;
  view.normalized = a.normalized;
  if (a.count == 0) return view;
  // count <= 2^30 and stride <= 252: no overflow in size_t.
  const size_t needed = a.byteOffset + (a.count - 1) * stride + element;
  if (a.byteOffset > bv.byteLength || needed > bv.byteLength) {
    throw InputError(path, item, "count " + std::to_string(a.count) + " at offset " + std::to_string(a.byteOffset) +
                                     " with stride " + std::to_string(stride) + " needs " + std::to_string(needed) +
                                     " bytes, but " + bv_name + " has " + std::to_string(bv.byteLength));
  }
  view.data = buffer.data.data() + bv.byteOffset + a.byteOffset;
  return view;
}

// One component as float, with the glTF normalisation rules for integer types.
inline float read_component(const unsigned char* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const float v = float(p[0]);
      return normalized ? v / 255.0f : v;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t s;
      std::memcpy(&s, p, 1);
      return normalized ? std::max(float(s) / 127.0f, -1.0f) : float(s);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t s;
      std::memcpy(&s, p, 2);
      return normalized ? float(s) / 65535.0f : float(s);
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t s;
      std::memcpy(&s, p, 2);
      return normalized ? std::max(float(s) / 32767.0f, -1.0f) : float(s);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t s;
      std::memcpy(&s, p, 4);
      return float(s);
    }
    default:
      return 0.0f;
  }
}

template <int N>
std::vector<glm::vec<N, float>> read_vectors(const AccessorView& view) {
  std::vector<glm::vec<N, float>> out(view.count);
  const int csize = component_size(view.component_type);
  for (size_t i = 0; i < view.count; ++i) {
    const unsigned char* p = view.data + i * view.stride;
    for (int k = 0; k < N; ++k) out[i][k] = read_component(p + k * csize, view.component_type, view.normalized);
  }
  return out;
}

std::vector<uint32_t> read_indices(const AccessorView& view, int accessor, const std::string& path) {
  if (view.components != 1) throw InputError(path, accessor_item(accessor), "indices must be SCALAR");
  std::vector<uint32_t> out(view.count);
  for (size_t i = 0; i < view.count; ++i) {
    const unsigned char* p = view.data + i * view.stride;
    switch (view.component_type) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        out[i] = p[0];
        break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t s;
        std::memcpy(&s, p, 2);
        out[i] = s;
        break;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t s;
        std::memcpy(&s, p, 4);
        out[i] = s;
        break;
      }
      default:
        throw InputError(path, accessor_item(accessor),
                         "index componentType " + std::to_string(view.component_type) +
                             " is not UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
    }
  }
  return out;
}

glm::dmat4 local_transform(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) {
    glm::dmat4 m(1.0);
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[size_t(c * 4 + r)];  // column-major, as glTF
    }
    return m;
  }
  glm::dmat4 t(1.0), r(1.0), s(1.0);
  if (node.translation.size() == 3) {
    t[3] = glm::dvec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
  }
  if (node.rotation.size() == 4) {
    glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);  // glTF: x, y, z, w
    const double len = glm::length(q);
    if (len > 0.0 && std::isfinite(len)) r = glm::mat4_cast(q / len);
  }
  if (node.scale.size() == 3) {
    s[0][0] = node.scale[0];
    s[1][1] = node.scale[1];
    s[2][2] = node.scale[2];
  }
  return t * r * s;
}

// Number-valued member of a JSON object value, if present.
bool get_number(const tinygltf::Value& object, const char* key, double& out) {
  if (!object.IsObject() || !object.Has(key)) return false;
  const tinygltf::Value& v = object.Get(key);
  if (!v.IsNumber()) return false;
  out = v.GetNumberAsDouble();
  return true;
}

std::string image_label(const tinygltf::Model& model, int image) {
  const tinygltf::Image& im = model.images[size_t(image)];
  std::string label = "images[" + std::to_string(image) + "]";
  if (!im.uri.empty() && im.uri.rfind("data:", 0) != 0) {
    label += " '" + im.uri + "'";
  } else if (!im.name.empty()) {
    label += " '" + im.name + "'";
  }
  return label;
}

void forward_warnings(const std::string& path, const std::string& text) {
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) warn(path + ": " + line);
    start = end + 1;
  }
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  for (char& c : s) {
    if (c == '\n') c = ' ';
  }
  return s;
}

// tinygltf image callback. It keeps the encoded bytes (decoding happens later, in
// parallel and only for images a material uses) and never fails the whole load: an
// image that cannot be decoded becomes a fallback texture with a warning. It is called
// from tinygltf's parser, so nothing may escape it as an exception.
bool keep_encoded_image(tinygltf::Image* image, const int image_idx, std::string* err, std::string* warn_text,
                        int, int, const unsigned char* bytes, int size, void* user_data) noexcept {
  try {
    image->image.clear();
    image->as_is = true;
    const auto* model = static_cast<const tinygltf::Model*>(user_data);
    if (image->bufferView >= 0 && model != nullptr) {
      // tinygltf hands us bufferView bytes without checking them against the buffer.
      bool inside = false;
      if (size_t(image->bufferView) < model->bufferViews.size()) {
        const tinygltf::BufferView& bv = model->bufferViews[size_t(image->bufferView)];
        if (bv.buffer >= 0 && size_t(bv.buffer) < model->buffers.size()) {
          const size_t n = model->buffers[size_t(bv.buffer)].data.size();
          inside = bv.byteOffset <= n && bv.byteLength <= n - bv.byteOffset;
        }
      }
      if (!inside) {
        if (warn_text) *warn_text += "image[" + std::to_string(image_idx) + "] bufferView lies outside its buffer\n";
        return true;
      }
    }
    if (bytes != nullptr && size > 0) image->image.assign(bytes, bytes + size);
    return true;
  } catch (...) {
    if (err) {
      try {
        *err += "out of memory reading image[" + std::to_string(image_idx) + "]\n";
      } catch (...) {
      }
    }
    return false;
  }
}

class GltfReader {
 public:
  GltfReader(const std::string& path, const tinygltf::Model& model, Scene& scene)
      : path_(path), model_(model), scene_(scene) {}

  void read() {
    for (const std::string& ext : model_.extensionsRequired) {
      if (ext != "KHR_lights_punctual" && ext != "KHR_materials_emissive_strength") {
        warn(path_ + ": required extension " + ext + " is not supported; the scene may render wrongly");
      }
    }
    read_materials();
    traverse_scene();
    build_textures();
  }

 private:
  struct TextureRequest {
    int image = -1;  // -1: no usable image, becomes the fallback
    bool srgb = false;
    int sampler = -1;
    std::string what;  // for messages
  };

  void read_materials() {
    material_map_.assign(model_.materials.size(), -1);
    for (size_t i = 0; i < model_.materials.size(); ++i) {
      const tinygltf::Material& gm = model_.materials[i];
      const std::string item = "materials[" + std::to_string(i) + "]";
      Material m;
      m.name = gm.name.empty() ? item : gm.name;
      m.model = MaterialModel::metallic_roughness;
      const tinygltf::PbrMetallicRoughness& pbr = gm.pbrMetallicRoughness;
      if (pbr.baseColorFactor.size() >= 3) {
        m.base_color = glm::vec3(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]), float(pbr.baseColorFactor[2]));
      }
      m.metallic = float(pbr.metallicFactor);
      m.roughness = float(pbr.roughnessFactor);
      m.base_color_texture = texture_for(pbr.baseColorTexture, true, item + ".baseColorTexture");
      m.metallic_roughness_texture = texture_for(pbr.metallicRoughnessTexture, false, item + ".metallicRoughnessTexture");
      m.normal_texture = texture_for(gm.normalTexture, false, item + ".normalTexture");
      m.normal_scale = float(gm.normalTexture.scale);
      if (gm.emissiveFactor.size() >= 3) {
        m.emissive_factor = glm::vec3(float(gm.emissiveFactor[0]), float(gm.emissiveFactor[1]), float(gm.emissiveFactor[2]));
      }
      m.emissive_texture = texture_for(gm.emissiveTexture, true, item + ".emissiveTexture");
      const auto strength = gm.extensions.find("KHR_materials_emissive_strength");
      if (strength != gm.extensions.end()) {
        double s = 1.0;
        if (get_number(strength->second, "emissiveStrength", s) && std::isfinite(s) && s >= 0.0) {
          m.emissive_strength = float(s);
        } else {
          warn(path_ + ": " + item + ": KHR_materials_emissive_strength without a valid emissiveStrength; using 1");
        }
      }
      m.double_sided = gm.doubleSided;
      material_map_[i] = int(scene_.materials.size());
      scene_.materials.push_back(std::move(m));
    }
  }

  // Returns the Scene texture index for a material's texture slot, or -1 for none.
  template <typename Info>  // tinygltf::TextureInfo or NormalTextureInfo
  int texture_for(const Info& info, bool srgb, const std::string& what) {
    const int texture_index = info.index;
    const int tex_coord = info.texCoord;
    if (texture_index < 0) return -1;
    if (info.extensions.count("KHR_texture_transform")) {
      warn(path_ + ": " + what + ": KHR_texture_transform is not supported; the texture is applied untransformed");
    }
    if (size_t(texture_index) >= model_.textures.size()) {
      warn(path_ + ": " + what + ": textures[" + std::to_string(texture_index) + "] does not exist; ignored");
      return -1;
    }
    if (tex_coord != 0) {
      warn(path_ + ": " + what + " uses TEXCOORD_" + std::to_string(tex_coord) + "; only TEXCOORD_0 is read");
    }
    const tinygltf::Texture& gt = model_.textures[size_t(texture_index)];
    int image = gt.source;
    if (image < 0 || size_t(image) >= model_.images.size()) {
      warn(path_ + ": " + what + ": textures[" + std::to_string(texture_index) + "] has no valid image source; using a fallback texture");
      image = -1;
    }
    int sampler = gt.sampler;
    if (sampler >= 0 && size_t(sampler) >= model_.samplers.size()) {
      warn(path_ + ": " + what + ": samplers[" + std::to_string(sampler) + "] does not exist; using REPEAT/LINEAR");
      sampler = -1;
    }
    const auto key = std::make_tuple(image, srgb, sampler);
    const auto found = texture_cache_.find(key);
    if (found != texture_cache_.end()) return found->second;
    const int index = int(requests_.size());
    requests_.push_back({image, srgb, sampler, what});
    texture_cache_.emplace(key, index);
    return index;
  }

  static TextureWrap wrap_mode(int gl) {
    switch (gl) {
      case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return TextureWrap::clamp_to_edge;
      case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return TextureWrap::mirrored_repeat;
      default: return TextureWrap::repeat;
    }
  }

  static TextureFilter filter_mode(int gl) {
    switch (gl) {
      case TINYGLTF_TEXTURE_FILTER_NEAREST:
      case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST:
      case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR:
        return TextureFilter::nearest;
      default:
        return TextureFilter::linear;
    }
  }

  // Decodes every image a material uses, each (image, colour space) once, on all cores.
  void build_textures() {
    struct Job {
      int image;
      bool srgb;
      Texture texture;
      std::string why;
      bool ok = false;
    };
    std::vector<Job> jobs;
    std::map<std::pair<int, bool>, size_t> job_of;
    for (const TextureRequest& r : requests_) {
      if (r.image < 0) continue;
      const auto key = std::make_pair(r.image, r.srgb);
      if (job_of.count(key)) continue;
      job_of.emplace(key, jobs.size());
      jobs.push_back({r.image, r.srgb, {}, {}, false});
    }
    std::atomic<size_t> next{0};
    auto worker = [&]() {
      for (size_t j = next++; j < jobs.size(); j = next++) {
        Job& job = jobs[j];
        try {
          const tinygltf::Image& im = model_.images[size_t(job.image)];
          const std::string name = image_label(model_, job.image);
          if (im.image.empty()) {
            job.why = "image data could not be loaded (missing or unreadable file)";
          } else {
            job.ok = decode_image_file_bytes(name, im.image.data(), im.image.size(), job.srgb, job.texture, job.why);
          }
        } catch (const std::exception& e) {
          job.ok = false;
          job.why = e.what();
        }
      }
    };
    const size_t threads = std::min<size_t>(jobs.size(), std::max(1u, std::thread::hardware_concurrency()));
    if (threads <= 1) {
      worker();
    } else {
      std::vector<std::thread> pool;
      for (size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
      worker();
      for (std::thread& t : pool) t.join();
    }

    std::vector<bool> warned(jobs.size(), false);
    std::vector<size_t> last_use(jobs.size(), 0);
    for (size_t i = 0; i < requests_.size(); ++i) {
      if (requests_[i].image >= 0) last_use[job_of.at(std::make_pair(requests_[i].image, requests_[i].srgb))] = i;
    }
    scene_.textures.resize(requests_.size());
    for (size_t i = 0; i < requests_.size(); ++i) {
      const TextureRequest& r = requests_[i];
      Texture& t = scene_.textures[i];
      const std::string name = r.image >= 0 ? image_label(model_, r.image) : r.what;
      bool ok = false;
      if (r.image >= 0) {
        const size_t j = job_of.at(std::make_pair(r.image, r.srgb));
        if (jobs[j].ok) {
          // Copies only when one image is used with several samplers.
          if (last_use[j] == i) {
            t = std::move(jobs[j].texture);
          } else {
            t = jobs[j].texture;
          }
          ok = true;
        } else if (!warned[j]) {
          warned[j] = true;
          warn(path_ + ": " + name + ": " + jobs[j].why + "; using a fallback texture");
        }
      }
      if (!ok) t = make_fallback_texture(name);
      t.name = name;
      if (r.sampler >= 0) {
        const tinygltf::Sampler& s = model_.samplers[size_t(r.sampler)];
        t.wrap_s = wrap_mode(s.wrapS);
        t.wrap_t = wrap_mode(s.wrapT);
        if (ok) {
          t.mag_filter = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ? TextureFilter::nearest : TextureFilter::linear;
          t.min_filter = s.minFilter < 0 ? TextureFilter::linear : filter_mode(s.minFilter);
        }
      }
    }
  }

  int default_material() {
    if (default_material_ < 0) {
      default_material_ = int(scene_.materials.size());
      scene_.materials.push_back(make_default_material());
    }
    return default_material_;
  }

  void traverse_scene() {
    std::vector<int> roots;
    if (!model_.scenes.empty()) {
      int s = model_.defaultScene;
      if (s < 0 || size_t(s) >= model_.scenes.size()) {
        if (s >= 0) warn(path_ + ": default scene " + std::to_string(s) + " does not exist; using scenes[0]");
        s = 0;
      }
      roots = model_.scenes[size_t(s)].nodes;
    } else {
      std::vector<bool> is_child(model_.nodes.size(), false);
      for (const tinygltf::Node& n : model_.nodes) {
        for (int c : n.children) {
          if (c >= 0 && size_t(c) < is_child.size()) is_child[size_t(c)] = true;
        }
      }
      for (size_t i = 0; i < model_.nodes.size(); ++i) {
        if (!is_child[i]) roots.push_back(int(i));
      }
    }

    // Explicit stack: a deep or cyclic hierarchy in a hostile file cannot overflow ours.
    std::vector<bool> visited(model_.nodes.size(), false);
    std::vector<std::pair<int, glm::dmat4>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
    while (!stack.empty()) {
      const auto [index, parent] = stack.back();
      stack.pop_back();
      const std::string item = "nodes[" + std::to_string(index) + "]";
      if (index < 0 || size_t(index) >= model_.nodes.size()) {
        warn(path_ + ": " + item + " does not exist; ignored");
        continue;
      }
      if (visited[size_t(index)]) {
        warn(path_ + ": " + item + " is reached twice (a cycle or a shared child); ignored the second time");
        continue;
      }
      visited[size_t(index)] = true;
      const tinygltf::Node& node = model_.nodes[size_t(index)];
      const glm::dmat4 world = parent * local_transform(node);
      if (node.mesh >= 0) add_mesh_instance(node, index, world);
      if (node.camera >= 0) add_camera(node, index, world);
      const auto light = node.extensions.find("KHR_lights_punctual");
      if (light != node.extensions.end()) add_light(light->second, index, world);
      for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.emplace_back(*c, world);
    }
  }

  void add_mesh_instance(const tinygltf::Node& node, int node_index, const glm::dmat4& world) {
    if (size_t(node.mesh) >= model_.meshes.size()) {
      warn(path_ + ": nodes[" + std::to_string(node_index) + "]: meshes[" + std::to_string(node.mesh) + "] does not exist; ignored");
      return;
    }
    const tinygltf::Mesh& gm = model_.meshes[size_t(node.mesh)];
    const glm::dmat3 linear(world);
    const double det = glm::determinant(linear);
    // A singular transform has no inverse; its cofactor matrix (det * inverse-transpose where
    // the inverse exists) still gives finite normals. The geometry it flattens has zero area
    // and finalize_scene drops it anyway.
    glm::dmat3 normal_matrix;
    if (det != 0.0) {
      normal_matrix = glm::transpose(glm::inverse(linear));
    } else {
      const glm::dvec3 c0 = linear[0], c1 = linear[1], c2 = linear[2];
      normal_matrix = glm::dmat3(glm::cross(c1, c2), glm::cross(c2, c0), glm::cross(c0, c1));
    }
    const bool flip = det < 0.0;

    for (size_t p = 0; p < gm.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = gm.primitives[p];
      const std::string item = "meshes[" + std::to_string(node.mesh) + "].primitives[" + std::to_string(p) + "]";
      const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
        warn(path_ + ": " + item + ": mode " + std::to_string(mode) + " (points or lines) is not rendered; skipped");
        continue;
      }
      const auto pos_it = prim.attributes.find("POSITION");
      if (pos_it == prim.attributes.end()) {
        warn(path_ + ": " + item + " has no POSITION attribute; skipped");
        continue;
      }
      const AccessorView pos = view_accessor(model_, pos_it->second, path_);
      if (pos.components != 3) {
        throw InputError(path_, accessor_item(pos_it->second), std::string("POSITION must be VEC3, not ") + type_name(model_.accessors[size_t(pos_it->second)].type));
      }
      // FLOAT in core glTF; 8- and 16-bit integers with KHR_mesh_quantization. 32-bit integers
      // are never valid attribute data and usually mean an index accessor given by mistake.
      if (pos.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
        throw InputError(path_, accessor_item(pos_it->second),
                         "POSITION componentType 5125 (UNSIGNED_INT) is not allowed; it must be FLOAT (5126)");
      }
      // Every node that instances a mesh copies it: a small file can ask for billions of triangles.
      vertex_budget_used_ += pos.count;
      if (vertex_budget_used_ > kMaxSceneElements) {
        throw InputError(path_, item, "the scene instances more than " + std::to_string(kMaxSceneElements) +
                                          " vertices in all (each node that uses a mesh copies it)");
      }
      Mesh mesh;
      mesh.name = gm.name.empty() ? (node.name.empty() ? item : node.name) : gm.name;
      if (gm.primitives.size() > 1) mesh.name += "#" + std::to_string(p);
      mesh.positions = read_vectors<3>(pos);
      for (glm::vec3& v : mesh.positions) v = glm::vec3(world * glm::dvec4(glm::dvec3(v), 1.0));

      const auto nrm_it = prim.attributes.find("NORMAL");
      if (nrm_it != prim.attributes.end()) {
        const AccessorView nrm = view_accessor(model_, nrm_it->second, path_);
        if (nrm.components != 3) throw InputError(path_, accessor_item(nrm_it->second), "NORMAL must be VEC3");
        if (nrm.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ||
            (nrm.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT && !nrm.normalized)) {
          throw InputError(path_, accessor_item(nrm_it->second),
                           "NORMAL componentType " + std::to_string(nrm.component_type) +
                               " must be FLOAT or normalized BYTE/SHORT");
        }
        if (nrm.count != pos.count) {
          throw InputError(path_, accessor_item(nrm_it->second), "NORMAL has " + std::to_string(nrm.count) +
                                                                    " elements but POSITION has " + std::to_string(pos.count));
        }
        mesh.normals = read_vectors<3>(nrm);
        for (glm::vec3& n : mesh.normals) n = glm::vec3(normal_matrix * glm::dvec3(n));
      }
      const auto uv_it = prim.attributes.find("TEXCOORD_0");
      if (uv_it != prim.attributes.end()) {
        const AccessorView uv = view_accessor(model_, uv_it->second, path_);
        if (uv.components != 2) throw InputError(path_, accessor_item(uv_it->second), "TEXCOORD_0 must be VEC2");
        if (uv.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT && !uv.normalized) {
          throw InputError(path_, accessor_item(uv_it->second), "TEXCOORD_0 must be FLOAT or normalized integers");
        }
        if (uv.count != pos.count) {
          throw InputError(path_, accessor_item(uv_it->second), "TEXCOORD_0 has " + std::to_string(uv.count) +
                                                                   " elements but POSITION has " + std::to_string(pos.count));
        }
        mesh.uvs = read_vectors<2>(uv);
      }

      std::vector<uint32_t> indices;
      if (prim.indices >= 0) {
        indices = read_indices(view_accessor(model_, prim.indices, path_), prim.indices, path_);
      } else {
        indices.resize(pos.count);
        for (size_t i = 0; i < pos.count; ++i) indices[i] = uint32_t(i);
      }
      triangle_budget_used_ += indices.size();
      if (triangle_budget_used_ > kMaxSceneElements) {
        throw InputError(path_, item, "the scene instances more than " + std::to_string(kMaxSceneElements) +
                                          " triangles in all (each node that uses a mesh copies it)");
      }
      build_triangles(mode, indices, item, mesh.triangles);
      if (flip) {
        for (glm::uvec3& t : mesh.triangles) std::swap(t.y, t.z);
      }

      if (prim.material < 0) {
        mesh.material = default_material();
      } else if (size_t(prim.material) >= material_map_.size()) {
        warn(path_ + ": " + item + ": materials[" + std::to_string(prim.material) + "] does not exist; using the default material");
        mesh.material = default_material();
      } else {
        mesh.material = material_map_[size_t(prim.material)];
      }
      scene_.meshes.push_back(std::move(mesh));
    }
  }

  void build_triangles(int mode, const std::vector<uint32_t>& idx, const std::string& item, std::vector<glm::uvec3>& out) {
    const size_t n = idx.size();
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (n % 3 != 0) warn(path_ + ": " + item + ": " + std::to_string(n) + " indices is not a multiple of 3; the rest ignored");
      out.reserve(n / 3);
      for (size_t i = 0; i + 2 < n; i += 3) out.emplace_back(idx[i], idx[i + 1], idx[i + 2]);
      return;
    }
    if (n < 3) return;
    out.reserve(n - 2);
    for (size_t i = 0; i + 2 < n; ++i) {
      glm::uvec3 t;
      if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        // glTF 2.0 spec 3.7.2.1: odd triangles swap their last two vertices to keep the winding.
        t = (i % 2 == 0) ? glm::uvec3(idx[i], idx[i + 1], idx[i + 2]) : glm::uvec3(idx[i], idx[i + 2], idx[i + 1]);
        // Repeated indices are how strips are stitched: not worth a warning.
        if (t.x == t.y || t.y == t.z || t.x == t.z) continue;
      } else {
        t = glm::uvec3(idx[i + 1], idx[i + 2], idx[0]);
      }
      out.push_back(t);
    }
  }

  void add_camera(const tinygltf::Node& node, int node_index, const glm::dmat4& world) {
    const std::string item = "nodes[" + std::to_string(node_index) + "]";
    if (size_t(node.camera) >= model_.cameras.size()) {
      warn(path_ + ": " + item + ": cameras[" + std::to_string(node.camera) + "] does not exist; ignored");
      return;
    }
    const tinygltf::Camera& gc = model_.cameras[size_t(node.camera)];
    const std::string cam_item = "cameras[" + std::to_string(node.camera) + "]";
    if (gc.type != "perspective") {
      warn(path_ + ": " + cam_item + ": " + (gc.type.empty() ? std::string("untyped") : gc.type) +
           " cameras are not supported; skipped");
      return;
    }
    SceneCamera cam;
    cam.name = !gc.name.empty() ? gc.name : (!node.name.empty() ? node.name : cam_item);
    // Rigid frame: keep -Z (view) and +Y (up) directions, drop scale and shear.
    glm::dvec3 z(world[2]), y(world[1]);
    const glm::dvec3 origin(world[3]);
    if (!(glm::length(z) > 0.0) || !(glm::length(y) > 0.0)) {
      warn(path_ + ": " + item + ": camera transform is singular; using identity rotation");
      z = glm::dvec3(0, 0, 1);
      y = glm::dvec3(0, 1, 0);
    }
    z = glm::normalize(z);
    y = y - glm::dot(y, z) * z;
    if (!(glm::length(y) > 1e-12)) y = std::abs(z.y) < 0.9 ? glm::dvec3(0, 1, 0) - z.y * z : glm::dvec3(1, 0, 0) - z.x * z;
    y = glm::normalize(y);
    const glm::dvec3 x = glm::cross(y, z);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(x, 0.0);
    m[1] = glm::dvec4(y, 0.0);
    m[2] = glm::dvec4(z, 0.0);
    m[3] = glm::dvec4(origin, 1.0);
    cam.camera_to_world = glm::mat4(m);

    const tinygltf::PerspectiveCamera& p = gc.perspective;
    if (p.yfov > 0.0 && p.yfov < kPi) {
      cam.yfov = float(p.yfov);
    } else {
      warn(path_ + ": " + cam_item + ": yfov " + std::to_string(p.yfov) + " out of (0, pi); using the default");
    }
    if (p.aspectRatio > 0.0 && std::isfinite(p.aspectRatio)) cam.aspect_ratio = float(p.aspectRatio);
    if (p.znear > 0.0 && std::isfinite(p.znear)) cam.znear = float(p.znear);
    if (p.zfar > 0.0 && std::isfinite(p.zfar)) cam.zfar = float(p.zfar);

    // Lens defaults: camera extras, else the node's extras (Blender exports custom
    // properties of the camera object there).
    for (const tinygltf::Value* extras : {&node.extras, &gc.extras}) {
      if (!extras->IsObject() || !extras->Has("fdof")) continue;
      const tinygltf::Value& f = extras->Get("fdof");
      double d = 0.0;
      if (get_number(f, "focus_distance", d)) {
        if (d > 0.0 && std::isfinite(d)) {
          cam.focus_distance = float(d);
        } else {
          warn(path_ + ": " + cam_item + ": extras.fdof.focus_distance " + std::to_string(d) + " must be positive; ignored");
        }
      }
      if (get_number(f, "fstop", d)) {
        if (d > 0.0 && std::isfinite(d)) {
          cam.fstop = float(d);
        } else {
          warn(path_ + ": " + cam_item + ": extras.fdof.fstop " + std::to_string(d) + " must be positive; ignored");
        }
      }
    }
    scene_.cameras.push_back(std::move(cam));
  }

  void add_light(const tinygltf::Value& ext, int node_index, const glm::dmat4& world) {
    const std::string item = "nodes[" + std::to_string(node_index) + "]";
    double index_d = -1.0;
    if (!get_number(ext, "light", index_d)) {
      warn(path_ + ": " + item + ": KHR_lights_punctual without a light index; ignored");
      return;
    }
    // Range-checked as a double: converting an out-of-range double to an integer is undefined.
    if (!(index_d >= 0.0 && index_d < double(model_.lights.size()))) {
      warn(path_ + ": " + item + ": KHR_lights_punctual light " + std::to_string(index_d) + " does not exist; ignored");
      return;
    }
    const size_t index = size_t(index_d);
    const tinygltf::Light& gl = model_.lights[index];
    const std::string light_item = "KHR_lights_punctual.lights[" + std::to_string(index) + "]";
    PunctualLight l;
    l.name = gl.name.empty() ? light_item : gl.name;
    if (gl.type == "point") {
      l.type = LightType::point;
    } else if (gl.type == "spot") {
      l.type = LightType::spot;
    } else if (gl.type == "directional") {
      l.type = LightType::directional;
    } else {
      warn(path_ + ": " + light_item + ": unknown light type '" + gl.type + "'; ignored");
      return;
    }
    l.position = glm::vec3(world * glm::dvec4(0.0, 0.0, 0.0, 1.0));
    glm::dvec3 dir = glm::dmat3(world) * glm::dvec3(0.0, 0.0, -1.0);
    if (glm::length(dir) > 0.0 && std::isfinite(glm::length(dir))) {
      l.direction = glm::vec3(glm::normalize(dir));
    } else {
      warn(path_ + ": " + item + ": light transform is singular; direction set to -Z");
    }
    if (gl.color.size() >= 3) l.color = glm::vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
    l.intensity = float(gl.intensity);
    l.range = gl.range > 0.0 ? float(gl.range) : 0.0f;
    if (l.type == LightType::spot) {
      double inner = gl.spot.innerConeAngle, outer = gl.spot.outerConeAngle;
      if (!(outer > 0.0 && outer <= kPi / 2) || !(inner >= 0.0 && inner < outer)) {
        warn(path_ + ": " + light_item + ": spot cone angles (inner " + std::to_string(inner) + ", outer " +
             std::to_string(outer) + ") out of 0 <= inner < outer <= pi/2; clamped");
        outer = std::clamp(std::isfinite(outer) ? outer : kPi / 4, 1e-4, kPi / 2);
        inner = std::clamp(std::isfinite(inner) ? inner : 0.0, 0.0, outer * 0.999);
      }
      l.inner_cone_angle = float(inner);
      l.outer_cone_angle = float(outer);
    }
    scene_.lights.push_back(std::move(l));
  }

  const std::string& path_;
  const tinygltf::Model& model_;
  Scene& scene_;
  std::vector<int> material_map_;
  int default_material_ = -1;
  std::vector<TextureRequest> requests_;
  std::map<std::tuple<int, bool, int>, int> texture_cache_;
  size_t vertex_budget_used_ = 0;
  size_t triangle_budget_used_ = 0;  // counted as indices: an upper bound on the triangles
};

bool has_extension_ci(const std::string& path, const char* ext) {
  const size_t n = std::strlen(ext);
  if (path.size() < n) return false;
  for (size_t i = 0; i < n; ++i) {
    if (std::tolower(static_cast<unsigned char>(path[path.size() - n + i])) != ext[i]) return false;
  }
  return true;
}

// tinygltf turns JSON into its Value tree (extras, extensions) by recursion, and nested
// arrays a few hundred thousand deep overflow the stack. Real files nest a dozen levels.
constexpr int kMaxJsonDepth = 256;

// Deepest nesting of arrays and objects in JSON text, strings skipped; stops counting once
// past `limit`.
int json_depth(const unsigned char* text, size_t size, int limit) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < size; ++i) {
    const unsigned char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

void check_json_depth(const std::string& name, const char* item, const unsigned char* text, size_t size) {
  if (json_depth(text, size, kMaxJsonDepth) > kMaxJsonDepth) {
    throw InputError(name, item, "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
}

// --- a light schema check ------------------------------------------------------------------
// tinygltf silently ignores an optional property of the wrong JSON type ("mesh": "floor"
// loads as a node without a mesh), and a scene then renders with parts missing and no word
// said. The properties fdof reads are checked here first, each error naming its JSON path.

enum class Kind { index, number, string, boolean, object, index_array, number_array, object_array };

const char* kind_text(Kind k) {
  switch (k) {
    case Kind::index: return "an integer";
    case Kind::number: return "a number";
    case Kind::string: return "a string";
    case Kind::boolean: return "true or false";
    case Kind::object: return "an object";
    case Kind::index_array: return "an array of integers";
    case Kind::number_array: return "an array of numbers";
    case Kind::object_array: return "an array of objects";
  }
  return "";
}

const char* json_type_text(const nlohmann::json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  if (v.is_object()) return "an object";
  return "something else";
}

bool is_integer(const nlohmann::json& v) {
  if (v.is_number_integer()) return true;
  if (!v.is_number_float()) return false;
  const double d = v.get<double>();
  return std::isfinite(d) && d == std::floor(d);
}

bool matches(const nlohmann::json& v, Kind k) {
  auto all = [&v](auto pred) {
    for (const nlohmann::json& e : v)
      if (!pred(e)) return false;
    return true;
  };
  switch (k) {
    case Kind::index: return is_integer(v);
    case Kind::number: return v.is_number();
    case Kind::string: return v.is_string();
    case Kind::boolean: return v.is_boolean();
    case Kind::object: return v.is_object();
    case Kind::index_array: return v.is_array() && all(is_integer);
    case Kind::number_array: return v.is_array() && all([](const nlohmann::json& e) { return e.is_number(); });
    case Kind::object_array: return v.is_array() && all([](const nlohmann::json& e) { return e.is_object(); });
  }
  return false;
}

class SchemaCheck {
 public:
  explicit SchemaCheck(const std::string& name) : name_(name) {}

  void document(const nlohmann::json& d) {
    if (!d.is_object()) throw InputError(name_, "", std::string("the JSON document is ") + json_type_text(d) + ", not an object");
    expect(d, "", {{"scene", Kind::index}, {"scenes", Kind::object_array}, {"nodes", Kind::object_array},
                   {"meshes", Kind::object_array}, {"accessors", Kind::object_array}, {"bufferViews", Kind::object_array},
                   {"buffers", Kind::object_array}, {"materials", Kind::object_array}, {"textures", Kind::object_array},
                   {"images", Kind::object_array}, {"samplers", Kind::object_array}, {"cameras", Kind::object_array},
                   {"extensions", Kind::object}, {"asset", Kind::object}});
    each(d, "scenes", {{"nodes", Kind::index_array}});
    each(d, "nodes", {{"camera", Kind::index}, {"mesh", Kind::index}, {"children", Kind::index_array},
                      {"matrix", Kind::number_array}, {"translation", Kind::number_array},
                      {"rotation", Kind::number_array}, {"scale", Kind::number_array}, {"extensions", Kind::object},
                      {"name", Kind::string}});
    each(d, "meshes", {{"primitives", Kind::object_array}, {"name", Kind::string}});
    if (d.contains("meshes")) {
      for (size_t m = 0; m < d["meshes"].size(); ++m) {
        const nlohmann::json& mesh = d["meshes"][m];
        if (!mesh.contains("primitives")) continue;
        const std::string at = "meshes[" + std::to_string(m) + "].primitives";
        for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
          const nlohmann::json& prim = mesh["primitives"][p];
          const std::string item = at + "[" + std::to_string(p) + "]";
          expect(prim, item, {{"attributes", Kind::object}, {"indices", Kind::index}, {"material", Kind::index},
                              {"mode", Kind::index}});
          if (prim.contains("attributes")) {
            for (const auto& [key, value] : prim["attributes"].items()) {
              if (!is_integer(value)) mismatch(item + ".attributes." + key, Kind::index, value);
            }
          }
        }
      }
    }
    each(d, "accessors", {{"bufferView", Kind::index}, {"byteOffset", Kind::index}, {"componentType", Kind::index},
                          {"count", Kind::index}, {"type", Kind::string}, {"normalized", Kind::boolean},
                          {"sparse", Kind::object}});
    each(d, "bufferViews", {{"buffer", Kind::index}, {"byteOffset", Kind::index}, {"byteLength", Kind::index},
                            {"byteStride", Kind::index}});
    each(d, "buffers", {{"byteLength", Kind::index}, {"uri", Kind::string}});
    each(d, "textures", {{"source", Kind::index}, {"sampler", Kind::index}});
    each(d, "images", {{"uri", Kind::string}, {"bufferView", Kind::index}, {"mimeType", Kind::string}});
    each(d, "samplers", {{"magFilter", Kind::index}, {"minFilter", Kind::index}, {"wrapS", Kind::index},
                         {"wrapT", Kind::index}});
    each(d, "cameras", {{"type", Kind::string}, {"perspective", Kind::object}});
    if (d.contains("cameras")) {
      for (size_t i = 0; i < d["cameras"].size(); ++i) {
        const nlohmann::json& c = d["cameras"][i];
        if (c.contains("perspective")) {
          expect(c["perspective"], "cameras[" + std::to_string(i) + "].perspective",
                 {{"yfov", Kind::number}, {"aspectRatio", Kind::number}, {"znear", Kind::number}, {"zfar", Kind::number}});
        }
      }
    }
    materials(d);
    lights(d);
  }

 private:
  struct Rule {
    const char* key;
    Kind kind;
  };

  [[noreturn]] void mismatch(const std::string& item, Kind k, const nlohmann::json& v) const {
    throw InputError(name_, item, std::string("must be ") + kind_text(k) + ", not " + json_type_text(v) +
                                      (v.is_number() ? " " + v.dump() : ""));
  }

  void expect(const nlohmann::json& object, const std::string& at, std::initializer_list<Rule> rules) const {
    if (!object.is_object()) return;
    for (const Rule& r : rules) {
      const auto it = object.find(r.key);
      if (it != object.end() && !matches(*it, r.kind)) mismatch(at.empty() ? r.key : at + "." + r.key, r.kind, *it);
    }
  }

  void each(const nlohmann::json& d, const char* array, std::initializer_list<Rule> rules) const {
    if (!d.contains(array)) return;
    const nlohmann::json& a = d[array];
    for (size_t i = 0; i < a.size(); ++i) expect(a[i], std::string(array) + "[" + std::to_string(i) + "]", rules);
  }

  void texture_info(const nlohmann::json& m, const std::string& at, const char* key) const {
    if (!m.is_object() || !m.contains(key)) return;
    const nlohmann::json& t = m[key];
    const std::string item = at + "." + key;
    if (!t.is_object()) mismatch(item, Kind::object, t);
    expect(t, item, {{"index", Kind::index}, {"texCoord", Kind::index}, {"scale", Kind::number}});
  }

  void materials(const nlohmann::json& d) const {
    if (!d.contains("materials")) return;
    for (size_t i = 0; i < d["materials"].size(); ++i) {
      const nlohmann::json& m = d["materials"][i];
      const std::string at = "materials[" + std::to_string(i) + "]";
      expect(m, at, {{"pbrMetallicRoughness", Kind::object}, {"emissiveFactor", Kind::number_array},
                     {"doubleSided", Kind::boolean}, {"name", Kind::string}, {"extensions", Kind::object}});
      texture_info(m, at, "normalTexture");
      texture_info(m, at, "emissiveTexture");
      if (m.contains("pbrMetallicRoughness")) {
        const nlohmann::json& pbr = m["pbrMetallicRoughness"];
        const std::string p = at + ".pbrMetallicRoughness";
        expect(pbr, p, {{"baseColorFactor", Kind::number_array}, {"metallicFactor", Kind::number},
                        {"roughnessFactor", Kind::number}});
        texture_info(pbr, p, "baseColorTexture");
        texture_info(pbr, p, "metallicRoughnessTexture");
      }
    }
  }

  void lights(const nlohmann::json& d) const {
    if (!d.contains("extensions") || !d["extensions"].is_object()) return;
    const nlohmann::json& e = d["extensions"];
    if (!e.contains("KHR_lights_punctual")) return;
    const nlohmann::json& k = e["KHR_lights_punctual"];
    if (!k.is_object()) mismatch("extensions.KHR_lights_punctual", Kind::object, k);
    expect(k, "extensions.KHR_lights_punctual", {{"lights", Kind::object_array}});
    if (!k.contains("lights")) return;
    for (size_t i = 0; i < k["lights"].size(); ++i) {
      const nlohmann::json& l = k["lights"][i];
      const std::string at = "KHR_lights_punctual.lights[" + std::to_string(i) + "]";
      expect(l, at, {{"type", Kind::string}, {"color", Kind::number_array}, {"intensity", Kind::number},
                     {"range", Kind::number}, {"spot", Kind::object}});
      if (l.contains("spot")) expect(l["spot"], at + ".spot", {{"innerConeAngle", Kind::number}, {"outerConeAngle", Kind::number}});
    }
  }

  const std::string& name_;
};

// Parses the JSON (for its syntax errors, reported uniformly) and checks the property types.
void check_json(const std::string& name, const char* item, const unsigned char* text, size_t size) {
  check_json_depth(name, item, text, size);
  nlohmann::json d;
  try {
    d = nlohmann::json::parse(text, text + size);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name, item, std::string("malformed JSON: ") + e.what());
  }
  SchemaCheck(name).document(d);
}

uint32_t read_u32le(const unsigned char* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}

// The GLB container (glTF 2.0 spec, section 4.4), checked here so that a bad file gets a
// message that says which part is wrong rather than tinygltf's "Invalid glTF binary".
void check_glb(const std::string& name, const unsigned char* bytes, size_t size) {
  if (size < 20) throw InputError(name, "GLB header", "file of " + std::to_string(size) + " bytes is shorter than the 20-byte header");
  if (std::memcmp(bytes, "glTF", 4) != 0) throw InputError(name, "GLB header", "wrong magic (not a binary glTF file)");
  const uint32_t version = read_u32le(bytes + 4);
  if (version != 2) throw InputError(name, "GLB header", "version " + std::to_string(version) + " is not 2");
  const uint32_t length = read_u32le(bytes + 8);
  if (length > size) {
    throw InputError(name, "GLB header", "length " + std::to_string(length) + " exceeds the file's " + std::to_string(size) + " bytes (truncated?)");
  }
  const uint32_t json_length = read_u32le(bytes + 12);
  if (read_u32le(bytes + 16) != 0x4E4F534Au) throw InputError(name, "GLB chunk 0", "is not a JSON chunk");
  if (json_length == 0 || uint64_t(json_length) + 20 > length) {
    throw InputError(name, "GLB JSON chunk", "length " + std::to_string(json_length) + " runs past the end of the " +
                                                 std::to_string(length) + "-byte file");
  }
  const uint64_t bin_start = 20 + uint64_t(json_length);
  if (bin_start < length) {
    if (bin_start + 8 > length) throw InputError(name, "GLB BIN chunk", "header is truncated");
    const uint32_t bin_length = read_u32le(bytes + bin_start);
    if (bin_start + 8 + bin_length > length) {
      throw InputError(name, "GLB BIN chunk", "length " + std::to_string(bin_length) + " runs past the end of the " +
                                                  std::to_string(length) + "-byte file");
    }
  }
  check_json(name, "GLB JSON chunk", bytes + 20, json_length);
}

// File access for tinygltf: only regular files inside the scene's folder (tinygltf would also
// try the working directory), of bounded size; never a write.
struct FileAccess {
  std::string prefix;  // JoinPath(folder, "") as tinygltf builds it; empty: no file access
};

bool fs_file_exists(const std::string& path, void* user) {
  const auto* access = static_cast<const FileAccess*>(user);
  if (access == nullptr || access->prefix.empty() || path.rfind(access->prefix, 0) != 0) return false;
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

std::string fs_expand(const std::string& path, void*) { return path; }

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  std::string why;
  if (!fs_file_exists(path, user)) {
    if (err) *err += "not a readable file inside the scene's folder";
    return false;
  }
  if (!read_input_file(path, kMaxInputFileBytes, *out, why)) {
    if (err) *err += why;
    return false;
  }
  return true;
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "fdof never writes through tinygltf";
  return false;
}

}  // namespace

Scene load_gltf_bytes(const std::string& name, const std::uint8_t* bytes, std::size_t size_bytes, bool binary,
                      const std::string& folder) {
  if (size_bytes > std::numeric_limits<unsigned int>::max()) {
    throw InputError(name, "", "files of 4 GiB or more are not supported");
  }
  if (bytes == nullptr || size_bytes == 0) throw InputError(name, "", "the file is empty");
  if (binary) {
    check_glb(name, bytes, size_bytes);
  } else {
    check_json(name, "", bytes, size_bytes);
  }

  FileAccess access;
  if (!folder.empty()) access.prefix = folder.back() == '/' ? folder : folder + "/";
  tinygltf::TinyGLTF loader;
  tinygltf::FsCallbacks fs;
  fs.FileExists = &fs_file_exists;
  fs.ExpandFilePath = &fs_expand;
  fs.ReadWholeFile = &fs_read;
  fs.WriteWholeFile = &fs_write;
  fs.user_data = &access;
  loader.SetFsCallbacks(fs);
  tinygltf::Model model;
  loader.SetImageLoader(&keep_encoded_image, &model);
  std::string err, warn_text;
  bool ok = false;
  try {
    if (binary) {
      ok = loader.LoadBinaryFromMemory(&model, &err, &warn_text, bytes, static_cast<unsigned int>(size_bytes), folder);
    } else {
      ok = loader.LoadASCIIFromString(&model, &err, &warn_text, reinterpret_cast<const char*>(bytes),
                                      static_cast<unsigned int>(size_bytes), folder);
    }
  } catch (const std::exception& e) {
    throw InputError(name, "", std::string("malformed glTF (") + e.what() + ")");
  }
  forward_warnings(name, warn_text);
  if (!ok) {
    // Some tinygltf failures (an empty embedded image, say) only explain themselves in the warnings.
    std::string why = trimmed(!err.empty() ? err : !warn_text.empty() ? warn_text : "malformed glTF");
    // tinygltf's words for a buffer or image file that fs_file_exists refused: not there, or not
    // a regular file inside the scene's folder.
    const std::string not_found = "File not found : ";
    if (why.rfind(not_found, 0) == 0) {
      const std::string file = why.substr(not_found.size());
      why = folder.empty() ? "the file '" + file + "' it refers to cannot be read: the scene came with no folder to read it from"
                           : "the file '" + file + "' it refers to is missing, or is not a regular file inside the scene's folder '" +
                                 folder + "'";
    }
    throw InputError(name, "", why);
  }
  if (!err.empty()) forward_warnings(name, err);  // non-fatal complaints tinygltf filed as errors

  Scene scene;
  scene.path = name;
  GltfReader(name, model, scene).read();
  return scene;
}

Scene load_gltf(const std::string& path) {
  const bool binary = has_extension_ci(path, ".glb");
  std::vector<std::uint8_t> bytes;
  std::string why;
  // glTF JSON beyond 1 GiB would need many times that as a parsed tree; GLB is capped at 4 GiB by its format.
  const size_t limit = binary ? kMaxInputFileBytes : (size_t(1) << 30);
  if (!read_input_file(path, limit, bytes, why)) throw InputError(path, "", why);
  const std::string folder = parent_folder(path);
  return load_gltf_bytes(path, bytes.data(), bytes.size(), binary, folder.empty() ? "." : folder);
}

}  // namespace fdof
