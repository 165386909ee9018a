#include "core/exr_io.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <Imath/ImathBox.h>
#include <stb/stb_image_write.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <stdexcept>

#include "core/error.h"

namespace fdof {
namespace {

// Attributes that OpenEXR itself owns (required header fields and multi-part bookkeeping).
// Letting users set them would either clash in type or corrupt the file, and reading them
// back would mix file structure into the user's metadata.
const std::set<std::string>& reserved_attribute_names() {
  static const std::set<std::string> names = {
      "channels",         "compression",        "dataWindow", "displayWindow",
      "lineOrder",        "pixelAspectRatio",   "screenWindowCenter",
      "screenWindowWidth", "tiles",             "type",       "name",
      "version",          "chunkCount",         "maxSamplesPerPixel"};
  return names;
}

std::string errno_text(int error_number) { return std::strerror(error_number); }

void validate(const std::string& path, const ExrFile& file) {
  if (file.width <= 0 || file.height <= 0) {
    throw InputError(path, "", "image size " + std::to_string(file.width) + " x " +
                                   std::to_string(file.height) + " is not positive");
  }
  // OpenEXR refuses an empty channel list; say so before a temporary file exists.
  if (file.channels.empty()) throw InputError(path, "", "no channels to write");
  const size_t pixel_count = size_t(file.width) * size_t(file.height);
  std::set<std::string> seen;
  for (const ExrChannel& channel : file.channels) {
    if (channel.name.empty()) throw InputError(path, "channel \"\"", "empty channel name");
    const std::string item = "channel " + channel.name;
    if (!seen.insert(channel.name).second) throw InputError(path, item, "duplicate channel name");
    if (channel.values.size() != pixel_count) {
      throw InputError(path, item,
                       std::to_string(channel.values.size()) + " values for " +
                           std::to_string(file.width) + " x " + std::to_string(file.height) +
                           " pixels");
    }
  }
  for (const auto& [name, value] : file.attributes) {
    if (name.empty()) throw InputError(path, "attribute \"\"", "empty attribute name");
    if (reserved_attribute_names().count(name)) {
      throw InputError(path, "attribute " + name, "name is reserved by OpenEXR");
    }
  }
}

void insert_attribute(Imf::Header& header, const std::string& name, const ExrAttribute& value) {
  if (const auto* s = std::get_if<std::string>(&value)) {
    header.insert(name, Imf::StringAttribute(*s));
  } else if (const auto* f = std::get_if<float>(&value)) {
    header.insert(name, Imf::FloatAttribute(*f));
  } else if (const auto* d = std::get_if<double>(&value)) {
    header.insert(name, Imf::DoubleAttribute(*d));
  } else if (const auto* i = std::get_if<int>(&value)) {
    header.insert(name, Imf::IntAttribute(*i));
  }
}

void write_exr_stream(const std::string& temp_path, const ExrFile& file) {
  Imf::Header header(file.width, file.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.lineOrder() = Imf::INCREASING_Y;
  for (const auto& [name, value] : file.attributes) insert_attribute(header, name, value);

  Imf::FrameBuffer frame_buffer;
  const Imath::V2i origin(0, 0);
  for (const ExrChannel& channel : file.channels) {
    header.channels().insert(channel.name, Imf::Channel(Imf::FLOAT));
    frame_buffer.insert(channel.name, Imf::Slice::Make(Imf::FLOAT, channel.values.data(), origin,
                                                       file.width, file.height));
  }

  // Our own ofstream rather than OutputFile(const char*): OutputFile writes the line offset
  // table in its destructor and swallows errors there, so only the stream state can tell us
  // whether the file is complete.
  std::ofstream out(temp_path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot create " + temp_path + ": " + errno_text(errno));
  {
    Imf::StdOFStream stream(out, temp_path.c_str());
    Imf::OutputFile output(stream, header);
    output.setFrameBuffer(frame_buffer);
    output.writePixels(file.height);
  }
  out.close();
  if (!out) throw std::runtime_error("cannot write " + temp_path + ": " + errno_text(errno));
}

// Writes `bytes` (all of them) to `temp_path`, reporting any stdio failure with its errno.
void write_whole_file(const std::string& temp_path, const std::vector<unsigned char>& bytes) {
  std::FILE* f = std::fopen(temp_path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot create " + temp_path + ": " + errno_text(errno));
  const size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  const int write_errno = errno;
  if (written != bytes.size()) {
    std::fclose(f);
    throw std::runtime_error("cannot write " + temp_path + ": " + errno_text(write_errno));
  }
  if (std::fclose(f) != 0) {
    throw std::runtime_error("cannot write " + temp_path + ": " + errno_text(errno));
  }
}

void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<unsigned char>*>(context);
  const auto* bytes = static_cast<const unsigned char*>(data);
  out->insert(out->end(), bytes, bytes + size);
}

// Encodes in memory first: stbi_write_png's own file path ignores fwrite/fclose errors.
void write_png_file(const std::string& path, int width, int height, int channels,
                    const unsigned char* bytes) {
  std::vector<unsigned char> encoded;
  if (!stbi_write_png_to_func(append_bytes, &encoded, width, height, channels, bytes,
                              width * channels)) {
    throw InputError(path, "", "PNG encoding failed");
  }
  try {
    write_atomically(path, [&](const std::string& temp) { write_whole_file(temp, encoded); });
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, "", e.what());
  }
}

// IEC 61966-2-1 encoding of a linear value in [0, 1].
inline float linear_to_srgb(float linear) {
  return linear <= 0.0031308f ? 12.92f * linear
                              : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

inline unsigned char encode_8bit(float value, float scale) {
  if (!std::isfinite(value)) return 0;
  float v = value * scale;
  if (std::isnan(v)) return 0;  // finite value times an infinite scale of 0
  v = std::clamp(v, 0.0f, 1.0f);
  return static_cast<unsigned char>(std::lround(linear_to_srgb(v) * 255.0f));
}

ExrFile read_exr_unchecked(const std::string& path) {
  Imf::InputFile input(path.c_str());
  const Imf::Header& header = input.header();
  const Imath::Box2i window = header.dataWindow();
  const long long width = (long long)window.max.x - window.min.x + 1;
  const long long height = (long long)window.max.y - window.min.y + 1;
  if (width <= 0 || height <= 0 || width > INT_MAX || height > INT_MAX) {
    throw std::runtime_error("invalid data window");
  }

  ExrFile file;
  file.width = int(width);
  file.height = int(height);
  const size_t pixel_count = size_t(width) * size_t(height);

  // Subsampled channels are read at their own resolution, then replicated to full size.
  struct Pending {
    size_t index;
    int x_sampling, y_sampling;
    std::vector<float> samples;
  };
  std::vector<Pending> pending;
  Imf::FrameBuffer frame_buffer;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    const Imf::Channel& channel = it.channel();
    ExrChannel out;
    out.name = it.name();
    if (channel.xSampling <= 1 && channel.ySampling <= 1) {
      out.values.assign(pixel_count, 0.0f);
      frame_buffer.insert(it.name(), Imf::Slice::Make(Imf::FLOAT, out.values.data(), window));
    } else {
      if (window.min.x % channel.xSampling != 0 || window.min.y % channel.ySampling != 0 ||
          width % channel.xSampling != 0 || height % channel.ySampling != 0) {
        throw std::runtime_error("channel " + out.name + ": data window not divisible by sampling");
      }
      Pending p{file.channels.size(), channel.xSampling, channel.ySampling, {}};
      p.samples.assign(pixel_count / (size_t(channel.xSampling) * channel.ySampling), 0.0f);
      pending.push_back(std::move(p));
      Pending& q = pending.back();
      frame_buffer.insert(it.name(),
                          Imf::Slice::Make(Imf::FLOAT, q.samples.data(), window, 0, 0,
                                           q.x_sampling, q.y_sampling));
    }
    file.channels.push_back(std::move(out));
  }
  // Slices for full-resolution channels point into file.channels[i].values; the vector
  // buffers do not move when file.channels reallocates (vectors are moved, not copied).
  input.setFrameBuffer(frame_buffer);
  input.readPixels(window.min.y, window.max.y);

  for (Pending& p : pending) {
    std::vector<float>& values = file.channels[p.index].values;
    values.resize(pixel_count);
    const size_t sample_row = size_t(width) / p.x_sampling;
    for (size_t y = 0; y < size_t(height); ++y) {
      for (size_t x = 0; x < size_t(width); ++x) {
        values[y * width + x] = p.samples[(y / p.y_sampling) * sample_row + x / p.x_sampling];
      }
    }
  }

  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string name = it.name();
    if (reserved_attribute_names().count(name)) continue;
    const Imf::Attribute& a = it.attribute();
    if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&a)) {
      file.attributes[name] = s->value();
    } else if (const auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a)) {
      file.attributes[name] = f->value();
    } else if (const auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&a)) {
      file.attributes[name] = d->value();
    } else if (const auto* i = dynamic_cast<const Imf::IntAttribute*>(&a)) {
      file.attributes[name] = i->value();
    }
  }
  return file;
}

}  // namespace

const ExrChannel* ExrFile::find(const std::string& name) const {
  for (const ExrChannel& channel : channels) {
    if (channel.name == name) return &channel;
  }
  return nullptr;
}

void ExrFile::add_image(const Image& image, const std::vector<std::string>& names) {
  if (names.size() != size_t(image.channels)) {
    throw std::invalid_argument("ExrFile::add_image: " + std::to_string(names.size()) +
                                " names for " + std::to_string(image.channels) + " channels");
  }
  if (image.pixels.size() != image.pixel_count() * size_t(image.channels)) {
    throw std::invalid_argument("ExrFile::add_image: pixel buffer does not match the image size");
  }
  if (channels.empty() && width == 0 && height == 0) {
    width = image.width;
    height = image.height;
  } else if (width != image.width || height != image.height) {
    throw std::invalid_argument("ExrFile::add_image: image is " + std::to_string(image.width) +
                                " x " + std::to_string(image.height) + ", file is " +
                                std::to_string(width) + " x " + std::to_string(height));
  }
  const size_t n = image.pixel_count();
  for (int c = 0; c < image.channels; ++c) {
    ExrChannel channel;
    channel.name = names[size_t(c)];
    channel.values.resize(n);
    for (size_t i = 0; i < n; ++i) channel.values[i] = image.pixels[i * image.channels + c];
    channels.push_back(std::move(channel));
  }
}

void write_exr(const std::string& path, const ExrFile& file) {
  validate(path, file);
  try {
    write_atomically(path, [&](const std::string& temp) { write_exr_stream(temp, file); });
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, "", e.what());
  } catch (...) {
    throw InputError(path, "", "unknown error while writing");
  }
}

ExrFile read_exr(const std::string& path) {
  try {
    return read_exr_unchecked(path);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, "", e.what());
  } catch (...) {
    throw InputError(path, "", "unknown error while reading");
  }
}

void write_png_tonemapped(const std::string& path, const Image& rgb, float exposure) {
  if (rgb.width <= 0 || rgb.height <= 0 || rgb.channels <= 0) {
    throw InputError(path, "", "empty image (" + std::to_string(rgb.width) + " x " +
                                   std::to_string(rgb.height) + " x " +
                                   std::to_string(rgb.channels) + ")");
  }
  if (rgb.pixels.size() != rgb.pixel_count() * size_t(rgb.channels)) {
    throw InputError(path, "", "pixel buffer does not match the image size");
  }
  // 1 or 2 channels: grey from the first; 3 or more: RGB from the first three (alpha dropped).
  const int out_channels = rgb.channels >= 3 ? 3 : 1;
  const float scale = std::exp2(exposure);
  const size_t n = rgb.pixel_count();
  std::vector<unsigned char> bytes(n * out_channels);
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < out_channels; ++c) {
      bytes[i * out_channels + c] = encode_8bit(rgb.pixels[i * rgb.channels + c], scale);
    }
  }
  write_png_file(path, rgb.width, rgb.height, out_channels, bytes.data());
}

void write_png_bytes(const std::string& path, int width, int height, int channels,
                     const unsigned char* bytes) {
  if (width <= 0 || height <= 0) {
    throw InputError(path, "", "image size " + std::to_string(width) + " x " +
                                   std::to_string(height) + " is not positive");
  }
  if (channels < 1 || channels > 4) {
    throw InputError(path, "", std::to_string(channels) + " channels (PNG takes 1 to 4)");
  }
  if (!bytes) throw InputError(path, "", "no pixel data");
  if ((long long)width * channels > INT_MAX) throw InputError(path, "", "image too wide");
  write_png_file(path, width, height, channels, bytes);
}

std::string temporary_path_for(const std::string& path) {
  static std::atomic<unsigned long long> counter{0};
  const size_t slash = path.find_last_of('/');
  const std::string directory = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  return directory + "." + base + ".tmp-" + std::to_string(long(::getpid())) + "-" +
         std::to_string(counter.fetch_add(1));
}

std::string replace_temporary_names(std::string message, const std::string& temporary, const std::string& path) {
  // A temporary's own temporaries are named "." + its name + ".tmp-...": the longest first.
  const size_t slash = temporary.find_last_of('/');
  const std::string inner = temporary.substr(0, slash == std::string::npos ? 0 : slash + 1) + "." +
                            temporary.substr(slash == std::string::npos ? 0 : slash + 1) + ".tmp-";
  for (const bool is_inner : {true, false}) {
    const std::string& name = is_inner ? inner : temporary;
    for (size_t at = message.find(name); at != std::string::npos; at = message.find(name, at + path.size())) {
      size_t end = at + name.size();
      if (is_inner)  // through the inner temporary's suffix, digits and dashes
        while (end < message.size() && (std::isdigit(static_cast<unsigned char>(message[end])) || message[end] == '-')) ++end;
      message.replace(at, end - at, path);
    }
  }
  return message;
}

std::string output_refusal(const std::string& path) {
  struct stat info;
  if (::lstat(path.c_str(), &info) != 0) return "";
  if (S_ISREG(info.st_mode) || S_ISLNK(info.st_mode)) return "";
  const char* kind = S_ISDIR(info.st_mode)    ? "a folder"
                     : S_ISCHR(info.st_mode)  ? "a character device"
                     : S_ISBLK(info.st_mode)  ? "a block device"
                     : S_ISFIFO(info.st_mode) ? "a FIFO"
                     : S_ISSOCK(info.st_mode) ? "a socket"
                                              : "not a regular file";
  return std::string("is ") + kind + ", not a file (outputs are renamed into place, which would replace it)";
}

void commit_temporary(const std::string& temp_path, const std::string& path) {
  if (const std::string why = output_refusal(path); !why.empty()) throw InputError(path, "", why);
  if (std::rename(temp_path.c_str(), path.c_str()) != 0) {
    const int error_number = errno;
    throw InputError(path, "", "cannot be put in place (renamed from its temporary): " + errno_text(error_number));
  }
  untrack_made_file(temp_path);
}

void discard_temporary(const std::string& temp_path) {
  std::remove(temp_path.c_str());
  untrack_made_file(temp_path);
}

Image read_reference_rgb(const std::string& flag, const std::string& path, int width, int height,
                         std::map<std::string, ExrAttribute>* attributes) {
  ExrFile ref;
  try {
    ref = read_exr(path);
  } catch (const InputError& e) {
    throw InputError(flag, "", e.what());
  }
  const ExrChannel* r = ref.find("R");
  const ExrChannel* g = ref.find("G");
  const ExrChannel* b = ref.find("B");
  if (!r || !g || !b) throw InputError(flag, path, "has no R, G, B channels");
  if (ref.width != width || ref.height != height)
    throw InputError(flag, path,
                     "is " + std::to_string(ref.width) + "x" + std::to_string(ref.height) + ", the image is " +
                         std::to_string(width) + "x" + std::to_string(height) + " (set --width/--height to match)");
  Image img(width, height, 3);
  for (size_t p = 0; p < img.pixel_count(); ++p) {
    img.pixels[p * 3 + 0] = r->values[p];
    img.pixels[p * 3 + 1] = g->values[p];
    img.pixels[p * 3 + 2] = b->values[p];
  }
  if (attributes) *attributes = std::move(ref.attributes);
  return img;
}

}  // namespace fdof
