// A 16-bit PNG written by hand, for tests of 16-bit textures: stb_image_write only writes 8-bit
// files, and zlib "stored" blocks need no compressor.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace fdof::test {

// `samples`: width * height * channels values, rows top first; channels 1 (grey) or 3 (RGB).
inline std::string encode_png16(int width, int height, int channels, const std::vector<uint16_t>& samples) {
  auto be32 = [](uint32_t v) { return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; };
  auto crc32 = [](const std::string& data) {
    uint32_t c = 0xFFFFFFFFu;
    for (unsigned char b : data) {
      c ^= b;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
  };
  auto chunk = [&](const std::string& type, const std::string& data) {
    return be32(uint32_t(data.size())) + type + data + be32(crc32(type + data));
  };
  std::string raw;  // scanlines: filter byte 0, then big-endian samples
  const int row = width * channels;
  for (int y = 0; y < height; ++y) {
    raw += '\0';
    for (int x = 0; x < row; ++x) {
      const uint16_t v = samples[size_t(y * row + x)];
      raw += char(v >> 8);
      raw += char(v & 0xFF);
    }
  }
  uint32_t a = 1, b = 0;  // Adler-32
  for (unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  const uint16_t len = uint16_t(raw.size()), nlen = uint16_t(~len);
  std::string z = "\x78\x01";
  z += '\x01';  // final stored block
  z += {char(len & 0xFF), char(len >> 8), char(nlen & 0xFF), char(nlen >> 8)};
  z += raw + be32((b << 16) | a);
  // 16 bits, colour type 0 (grey) or 2 (RGB), deflate, no filter, no interlace.
  const std::string ihdr = be32(uint32_t(width)) + be32(uint32_t(height)) + std::string{16, char(channels == 3 ? 2 : 0), 0, 0, 0};
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IDAT", z) + chunk("IEND", "");
}

}  // namespace fdof::test
