// The image on screen: float textures per layer ("beauty", "depth", ...), the shader program
// that maps them to display colours (shaders/image.vert, image.frag, read at run time) and the
// quad they are drawn on. UI thread only: every call needs the GL context current.
//
// The display transform runs once per change (new pixels, exposure, view) into an 8-bit
// texture at the image's resolution; each frame only presents that texture (present.frag).
// On software GL (llvmpipe) the full transform every frame cost most of a core.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "app/viewer/false_colour.h"
#include "app/viewer/views.h"
#include "core/image.h"

namespace fdof::view {

// How a layer becomes display colours.
struct DrawSettings {
  std::string layer;
  ViewKind kind = ViewKind::colour;
  float exposure_ev = 0.0f;  // colour: value * 2^EV
  bool tonemap = false;      // colour: ACES filmic fit instead of clamping
  float range_min = 0.0f;    // scalar: value at the cold end of the colour map
  float range_max = 1.0f;    // scalar: value at the hot end
  bool log_scale = false;    // scalar
  bool operator==(const DrawSettings&) const = default;
};

// Reads the default framebuffer's back buffer (call after drawing, before the swap) as 8-bit
// RGB, top row first.
std::vector<unsigned char> read_window_rgb(int framebuffer_width, int framebuffer_height);

class GlImage {
 public:
  // Compiles the shaders in shader_dir; throws std::runtime_error with the GL log on failure.
  explicit GlImage(const std::string& shader_dir);
  ~GlImage();
  GlImage(const GlImage&) = delete;
  GlImage& operator=(const GlImage&) = delete;

  // Uploads a float image (1, 3 or 4 channels); glTexSubImage2D when the size is unchanged.
  void upload(const std::string& layer, const Image& image);
  // Allocates a layer's texture, and the display texture, at a size, and writes every page of
  // both: software GL takes its storage from the heap lazily, and the first touch of fresh
  // pages (2 MiB pages are zeroed, and may wait on the kernel's compaction) cost the frame of
  // the first upload 25 ms or more at 1280x720. Done while the scene loads, that frame only
  // copies. Nothing if the layer already has that size.
  void reserve(const std::string& layer, int width, int height, int channels);
  bool has(const std::string& layer) const { return layers_.count(layer) > 0; }
  // Forgets a layer whose data is gone (a reference of another scene): it draws as missing.
  void remove(const std::string& layer);

  // Draws a layer with its top-left at `viewport.offset` (window pixels) scaled by its zoom.
  void draw(const DrawSettings& settings, const ImageViewport& viewport, int window_width, int window_height);
  // The layer as displayed, at its own resolution: 8-bit RGB, top row first. Empty if the
  // layer is missing.
  std::vector<unsigned char> render_native(const DrawSettings& settings, int& width, int& height);

  // Draws every view kind once (clear the window afterwards): software GL compiles shader
  // variants on first use, which would otherwise stall the first frames that need them.
  void warm_up(int window_width, int window_height);

  // 256x1 RGBA8 texture of false_colour(), for legends (ImGui::Image).
  unsigned colormap_texture() const { return colormap_; }

  // The sample overlay: points at image positions coloured by lens count (log scale from 1
  // to the largest). At most kMaxOverlayPoints are kept, evenly strided.
  static constexpr size_t kMaxOverlayPoints = 400000;
  void upload_samples(const std::vector<glm::vec2>& positions, const std::vector<uint32_t>& lens_counts);
  void draw_samples(const ImageViewport& viewport, int window_width, int window_height);
  // The most lens samples an uploaded point has: the top of the overlay's colour scale (0 = none).
  uint32_t samples_max_lens() const { return samples_max_lens_; }

 private:
  struct Layer {
    unsigned texture = 0;
    int width = 0, height = 0, channels = 0;
    uint64_t version = 0;  // bumped by every upload
  };
  // Binds the layer's texture (made if it has none) with storage of that size and format,
  // allocated from `data` (undefined if null) when the layer had another; true if it was.
  bool bind_layer(Layer& layer, int width, int height, int channels, const float* data);
  // Brings the display texture up to date with the layer and settings; false if no layer.
  bool update_display(const DrawSettings& settings);

  unsigned program_ = 0, present_program_ = 0, samples_program_ = 0;
  unsigned samples_vao_ = 0, samples_vbo_ = 0;
  int samples_count_ = 0;
  float samples_log_max_ = 0.0f;
  uint32_t samples_max_lens_ = 0;
  int u_samples_viewport_ = -1, u_samples_window_ = -1, u_samples_log_max_ = -1, u_samples_size_ = -1,
      u_samples_colormap_ = -1;
  unsigned vao_ = 0;
  unsigned colormap_ = 0;
  std::map<std::string, Layer> layers_;
  uint64_t next_version_ = 1;
  // The display texture and what it holds.
  unsigned display_texture_ = 0, display_fbo_ = 0;
  int display_width_ = 0, display_height_ = 0;
  DrawSettings display_settings_;
  uint64_t display_version_ = 0;  // 0 = nothing
  int u_rect_ = -1, u_image_ = -1, u_colormap_ = -1, u_mode_ = -1, u_exposure_ = -1, u_tonemap_ = -1,
      u_range_ = -1, u_log_ = -1, u_no_data_ = -1, u_present_rect_ = -1, u_present_image_ = -1;
};

}  // namespace fdof::view
