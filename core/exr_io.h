// Multi-layer OpenEXR files: named float channels (e.g. "R", "Z", "N.X", "albedo.R") plus
// header attributes. Writes go to a temporary file that is renamed into place, so a failure
// never leaves a half-written file.
#pragma once
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "core/made_files.h"

namespace fdof {

using ExrAttribute = std::variant<std::string, float, double, int>;

struct ExrChannel {
  std::string name;          // full channel name, layer prefix included ("albedo.R")
  std::vector<float> values; // width * height, row 0 = top
};

struct ExrFile {
  int width = 0;
  int height = 0;
  std::vector<ExrChannel> channels;
  std::map<std::string, ExrAttribute> attributes;

  const ExrChannel* find(const std::string& name) const;
  // Adds the channels of `image` named by `names` (one per image channel).
  void add_image(const Image& image, const std::vector<std::string>& names);
};

// Throws InputError (path, "", reason) on failure. Channels are written as 32-bit float,
// ZIP-compressed; attributes as string, float, double or int header attributes.
void write_exr(const std::string& path, const ExrFile& file);
ExrFile read_exr(const std::string& path);
// The R, G, B channels of an EXR that must be width x height (a reference to measure against);
// InputError naming `flag` and the file when it cannot be read, lacks a channel or is the
// wrong size.
// attributes, if given, receives the file's header attributes (the lens a render was made with).
Image read_reference_rgb(const std::string& flag, const std::string& path, int width, int height,
                         std::map<std::string, ExrAttribute>* attributes = nullptr);

// Tone-mapped 8-bit sRGB PNG of an RGB(A) image: value * 2^exposure, clamped, sRGB-encoded.
void write_png_tonemapped(const std::string& path, const Image& rgb, float exposure = 0.0f);
// 8-bit RGB(A) PNG of already-encoded bytes (w * h * channels).
void write_png_bytes(const std::string& path, int width, int height, int channels,
                     const unsigned char* bytes);

// Writes a file atomically: `write(temp_path)` then rename to path. Removes the temporary
// file on any exception and rethrows, and on a signal in a program that installed
// remove_made_files_on_signals (fdof does; fdof-view stops on SIGINT after its writes end).
template <class WriteFn>
void write_atomically(const std::string& path, WriteFn&& write);
std::string temporary_path_for(const std::string& path);
// Why an output cannot go to `path`, or "" where it can: a file is put in place by a rename,
// which would replace a folder's entry, a device (/dev/null, for root), a FIFO or a socket with a
// plain file, so only an absent path, a regular file or a symbolic link (replaced, not followed:
// following it would replace files that the kernel's protected_symlinks keeps links from
// reaching) can be written.
std::string output_refusal(const std::string& path);
// `message` with every temporary made for `path` by temporary_path_for (and those made for
// them in turn, whose names begin with it) named as `path`: what a user is told of a write.
std::string replace_temporary_names(std::string message, const std::string& temporary, const std::string& path);
// Both untrack the temporary (track_made_file) once it is gone.
void commit_temporary(const std::string& temp_path, const std::string& path);
void discard_temporary(const std::string& temp_path);

template <class WriteFn>
void write_atomically(const std::string& path, WriteFn&& write) {
  const std::string temp = temporary_path_for(path);
  track_made_file(temp);
  try {
    write(temp);
    commit_temporary(temp, path);
  } catch (const InputError& e) {
    discard_temporary(temp);
    throw InputError(replace_temporary_names(e.what(), temp, path));
  } catch (...) {
    discard_temporary(temp);
    throw;
  }
}

}  // namespace fdof
