#include "app/viewer/gl_image.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "app/viewer/gl_functions.h"
#include "core/integrator.h"

namespace fdof::view {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read shader " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

GLuint compile(GLenum type, const std::string& path) {
  const std::string source = read_text(path);
  const GLuint shader = gl.CreateShader(type);
  const char* text = source.c_str();
  gl.ShaderSource(shader, 1, &text, nullptr);
  gl.CompileShader(shader);
  GLint ok = 0;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096] = {};
    gl.GetShaderInfoLog(shader, sizeof log, nullptr, log);
    gl.DeleteShader(shader);
    throw std::runtime_error(path + ": " + log);
  }
  return shader;
}

void set_filtering() {
  // Nearest when magnified: zooming in is for looking at individual samples.
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

}  // namespace

std::vector<unsigned char> read_window_rgb(int width, int height) {
  std::vector<unsigned char> bottom_up(size_t(width) * size_t(height) * 3);
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  gl.ReadBuffer(GL_BACK);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, bottom_up.data());
  std::vector<unsigned char> top_down(bottom_up.size());
  const size_t row = size_t(width) * 3;
  for (int y = 0; y < height; ++y)
    std::copy_n(bottom_up.data() + size_t(height - 1 - y) * row, row, top_down.data() + size_t(y) * row);
  return top_down;
}

static GLuint link(const std::string& vertex_path, const std::string& fragment_path) {
  const GLuint vs = compile(GL_VERTEX_SHADER, vertex_path);
  GLuint fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, fragment_path);
  } catch (...) {
    gl.DeleteShader(vs);
    throw;
  }
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vs);
  gl.AttachShader(program, fs);
  gl.LinkProgram(program);
  gl.DeleteShader(vs);
  gl.DeleteShader(fs);
  GLint ok = 0;
  gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096] = {};
    gl.GetProgramInfoLog(program, sizeof log, nullptr, log);
    gl.DeleteProgram(program);
    throw std::runtime_error("linking " + fragment_path + ": " + std::string(log));
  }
  return program;
}

static void quad_state() {
  gl.Disable(GL_BLEND);
  gl.Disable(GL_SCISSOR_TEST);
  gl.Disable(GL_DEPTH_TEST);
  gl.Disable(GL_CULL_FACE);
}

GlImage::GlImage(const std::string& shader_dir) {
  program_ = link(shader_dir + "/image.vert", shader_dir + "/image.frag");
  try {
    present_program_ = link(shader_dir + "/image.vert", shader_dir + "/present.frag");
    samples_program_ = link(shader_dir + "/samples.vert", shader_dir + "/samples.frag");
  } catch (...) {
    gl.DeleteProgram(program_);
    if (present_program_) gl.DeleteProgram(present_program_);
    throw;
  }
  u_samples_viewport_ = gl.GetUniformLocation(samples_program_, "u_viewport");
  u_samples_window_ = gl.GetUniformLocation(samples_program_, "u_window");
  u_samples_log_max_ = gl.GetUniformLocation(samples_program_, "u_log_max_lens");
  u_samples_size_ = gl.GetUniformLocation(samples_program_, "u_point_size");
  u_samples_colormap_ = gl.GetUniformLocation(samples_program_, "u_colormap");
  gl.GenVertexArrays(1, &samples_vao_);
  gl.GenBuffers(1, &samples_vbo_);
  gl.BindVertexArray(samples_vao_);
  gl.BindBuffer(GL_ARRAY_BUFFER, samples_vbo_);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  gl.EnableVertexAttribArray(0);
  gl.BindVertexArray(0);
  u_rect_ = gl.GetUniformLocation(program_, "u_rect");
  u_image_ = gl.GetUniformLocation(program_, "u_image");
  u_colormap_ = gl.GetUniformLocation(program_, "u_colormap");
  u_mode_ = gl.GetUniformLocation(program_, "u_mode");
  u_exposure_ = gl.GetUniformLocation(program_, "u_exposure");
  u_tonemap_ = gl.GetUniformLocation(program_, "u_tonemap");
  u_range_ = gl.GetUniformLocation(program_, "u_range");
  u_log_ = gl.GetUniformLocation(program_, "u_log");
  u_no_data_ = gl.GetUniformLocation(program_, "u_no_data");
  u_present_rect_ = gl.GetUniformLocation(present_program_, "u_rect");
  u_present_image_ = gl.GetUniformLocation(present_program_, "u_image");
  // Core profile draws need a vertex array object bound, even with no attributes.
  gl.GenVertexArrays(1, &vao_);

  unsigned char table[256 * 4];
  for (int i = 0; i < 256; ++i) {
    const std::array<float, 3> c = false_colour(float(i) / 255.0f);
    for (int k = 0; k < 3; ++k) table[i * 4 + k] = (unsigned char)std::lround(c[size_t(k)] * 255.0f);
    table[i * 4 + 3] = 255;
  }
  gl.GenTextures(1, &colormap_);
  gl.BindTexture(GL_TEXTURE_2D, colormap_);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 256, 1, 0, GL_RGBA, GL_UNSIGNED_BYTE, table);
  set_filtering();
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl.GenFramebuffers(1, &display_fbo_);
}

GlImage::~GlImage() {
  for (auto& [name, layer] : layers_) gl.DeleteTextures(1, &layer.texture);
  gl.DeleteTextures(1, &colormap_);
  if (display_texture_) gl.DeleteTextures(1, &display_texture_);
  gl.DeleteFramebuffers(1, &display_fbo_);
  gl.DeleteVertexArrays(1, &vao_);
  gl.DeleteProgram(program_);
  gl.DeleteProgram(present_program_);
  gl.DeleteProgram(samples_program_);
  gl.DeleteBuffers(1, &samples_vbo_);
  gl.DeleteVertexArrays(1, &samples_vao_);
}

void GlImage::upload_samples(const std::vector<glm::vec2>& positions, const std::vector<uint32_t>& lens_counts) {
  const size_t n = std::min(positions.size(), lens_counts.size());
  const size_t stride = std::max<size_t>(1, (n + kMaxOverlayPoints - 1) / kMaxOverlayPoints);
  std::vector<float> data;
  data.reserve(3 * (n / stride + 1));
  uint32_t max_lens = 1;
  for (size_t i = 0; i < n; i += stride) {
    data.push_back(positions[i].x);
    data.push_back(positions[i].y);
    data.push_back(float(lens_counts[i]));
    max_lens = std::max(max_lens, lens_counts[i]);
  }
  samples_count_ = int(data.size() / 3);
  samples_log_max_ = std::log(float(max_lens));
  samples_max_lens_ = samples_count_ > 0 ? max_lens : 0;
  gl.BindBuffer(GL_ARRAY_BUFFER, samples_vbo_);
  gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, 0);
}

void GlImage::draw_samples(const ImageViewport& viewport, int window_width, int window_height) {
  if (samples_count_ == 0) return;
  quad_state();
  gl.Viewport(0, 0, window_width, window_height);
  gl.Enable(GL_PROGRAM_POINT_SIZE);
  gl.UseProgram(samples_program_);
  gl.Uniform4f(u_samples_viewport_, viewport.offset.x, viewport.offset.y, viewport.zoom, 0.0f);
  gl.Uniform2f(u_samples_window_, float(window_width), float(window_height));
  gl.Uniform1f(u_samples_log_max_, samples_log_max_);
  // Points grow with the zoom so that they stay visible and do not cover one another.
  gl.Uniform1f(u_samples_size_, std::clamp(viewport.zoom * 0.6f, 1.0f, 6.0f));
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, colormap_);
  gl.Uniform1i(u_samples_colormap_, 0);
  gl.BindVertexArray(samples_vao_);
  gl.DrawArrays(GL_POINTS, 0, samples_count_);
  gl.BindVertexArray(0);
  gl.Disable(GL_PROGRAM_POINT_SIZE);
}

void GlImage::remove(const std::string& name) {
  const auto it = layers_.find(name);
  if (it == layers_.end()) return;
  gl.DeleteTextures(1, &it->second.texture);
  layers_.erase(it);
  display_version_ = 0;
}

// The pixel format and the internal format of a float layer; false for an unsupported count.
static bool float_formats(int channels, GLenum& format, GLenum& internal) {
  switch (channels) {
    case 1: format = GL_RED; internal = GL_R32F; return true;
    case 3: format = GL_RGB; internal = GL_RGB32F; return true;
    case 4: format = GL_RGBA; internal = GL_RGBA32F; return true;
    default: return false;
  }
}

bool GlImage::bind_layer(Layer& layer, int width, int height, int channels, const float* data) {
  GLenum format, internal;
  float_formats(channels, format, internal);
  if (!layer.texture) gl.GenTextures(1, &layer.texture);
  gl.BindTexture(GL_TEXTURE_2D, layer.texture);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
  if (layer.width == width && layer.height == height && layer.channels == channels) return false;
  gl.TexImage2D(GL_TEXTURE_2D, 0, GLint(internal), width, height, 0, format, GL_FLOAT, data);
  set_filtering();
  layer.width = width;
  layer.height = height;
  layer.channels = channels;
  return true;
}

void GlImage::upload(const std::string& name, const Image& image) {
  GLenum format, internal;
  if (image.width <= 0 || image.height <= 0 || !float_formats(image.channels, format, internal)) return;
  Layer& layer = layers_[name];
  if (!bind_layer(layer, image.width, image.height, image.channels, image.pixels.data()))
    gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, image.width, image.height, format, GL_FLOAT, image.pixels.data());
  layer.version = next_version_++;
}

void GlImage::reserve(const std::string& name, int width, int height, int channels) {
  GLenum format, internal;
  if (width <= 0 || height <= 0 || !float_formats(channels, format, internal)) return;
  Layer& layer = layers_[name];
  if (!bind_layer(layer, width, height, channels, nullptr)) return;  // already that size
  // Zeros written a band of rows at a time: the source stays small (a whole zero image would be
  // fresh pages of its own).
  const Image band(width, std::min(height, 64), channels, 0.0f);
  for (int y = 0; y < height; y += band.height)
    gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, y, width, std::min(band.height, height - y), format, GL_FLOAT, band.pixels.data());
  layer.version = next_version_++;
  // The display texture at that size, drawn once (the zeros): its pages written too.
  DrawSettings s;
  s.layer = name;
  update_display(s);
  display_version_ = 0;
}

bool GlImage::update_display(const DrawSettings& s) {
  const auto it = layers_.find(s.layer);
  if (it == layers_.end()) return false;
  const Layer& layer = it->second;
  if (display_version_ == layer.version && display_settings_ == s) return true;
  if (display_width_ != layer.width || display_height_ != layer.height) {
    if (!display_texture_) gl.GenTextures(1, &display_texture_);
    gl.BindTexture(GL_TEXTURE_2D, display_texture_);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, layer.width, layer.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    set_filtering();
    display_width_ = layer.width;
    display_height_ = layer.height;
    gl.BindFramebuffer(GL_FRAMEBUFFER, display_fbo_);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, display_texture_, 0);
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, display_fbo_);
  const bool complete = gl.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
  if (complete) {
    GLint old_viewport[4];
    gl.GetIntegerv(GL_VIEWPORT, old_viewport);
    gl.Viewport(0, 0, layer.width, layer.height);
    quad_state();
    gl.UseProgram(program_);
    gl.ActiveTexture(GL_TEXTURE1);
    gl.BindTexture(GL_TEXTURE_2D, colormap_);
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D, layer.texture);
    gl.Uniform1i(u_image_, 0);
    gl.Uniform1i(u_colormap_, 1);
    gl.Uniform1i(u_mode_, s.kind == ViewKind::colour ? 0 : 1);
    gl.Uniform1f(u_exposure_, std::exp2(s.exposure_ev));
    gl.Uniform1i(u_tonemap_, s.tonemap ? 1 : 0);
    gl.Uniform2f(u_range_, s.range_min, s.range_max);
    gl.Uniform1i(u_log_, s.log_scale ? 1 : 0);
    gl.Uniform1f(u_no_data_, 0.5f * kMissDepth);
    // Image row 0 at framebuffer row 0: texture t = 0 is the top row, as in the layers.
    gl.Uniform4f(u_rect_, -1.0f, -1.0f, 1.0f, 1.0f);
    gl.BindVertexArray(vao_);
    gl.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    gl.BindVertexArray(0);
    gl.UseProgram(0);
    gl.Viewport(old_viewport[0], old_viewport[1], old_viewport[2], old_viewport[3]);
    display_version_ = layer.version;
    display_settings_ = s;
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  return complete;
}

void GlImage::draw(const DrawSettings& s, const ImageViewport& vp, int window_width, int window_height) {
  if (window_width <= 0 || window_height <= 0 || !update_display(s)) return;
  const glm::vec2 a = vp.to_window(glm::vec2(0.0f));
  const glm::vec2 b = vp.to_window(glm::vec2(float(display_width_), float(display_height_)));
  const auto ndc_x = [&](float x) { return 2.0f * x / float(window_width) - 1.0f; };
  const auto ndc_y = [&](float y) { return 1.0f - 2.0f * y / float(window_height); };
  quad_state();
  gl.UseProgram(present_program_);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, display_texture_);
  gl.Uniform1i(u_present_image_, 0);
  gl.Uniform4f(u_present_rect_, ndc_x(a.x), ndc_y(a.y), ndc_x(b.x), ndc_y(b.y));
  gl.BindVertexArray(vao_);
  gl.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  gl.BindVertexArray(0);
  gl.UseProgram(0);
}

std::vector<unsigned char> GlImage::render_native(const DrawSettings& s, int& width, int& height) {
  if (!update_display(s)) return {};
  width = display_width_;
  height = display_height_;
  std::vector<unsigned char> rgba(size_t(width) * size_t(height) * 4), rgb(size_t(width) * size_t(height) * 3);
  gl.BindFramebuffer(GL_FRAMEBUFFER, display_fbo_);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  // Framebuffer row 0 holds image row 0, so rows come back top row first.
  gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  for (size_t p = 0; p < size_t(width) * size_t(height); ++p)
    for (size_t c = 0; c < 3; ++c) rgb[p * 3 + c] = rgba[p * 4 + c];
  return rgb;
}

void GlImage::warm_up(int window_width, int window_height) {
  // llvmpipe specialises texture sampling on whether each side is a power of two, so each
  // combination is drawn for each layer format. It runs while the scene loads.
  const int sides[][2] = {{3, 3}, {4, 4}, {4, 3}, {3, 4}};
  for (const auto& side : sides)
    for (int channels : {4, 1}) {
      upload("__warm", Image(side[0], side[1], channels, 0.5f));
      DrawSettings s;  // the view kind is a uniform: it needs no variant of its own
      s.layer = "__warm";
      draw(s, ImageViewport{}, window_width, window_height);
      gl.DeleteTextures(1, &layers_["__warm"].texture);
      layers_.erase("__warm");
    }
  display_version_ = 0;
}

}  // namespace fdof::view
