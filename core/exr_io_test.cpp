#include "core/exr_io.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <OpenEXR/ImfVecAttribute.h>
#include <Imath/half.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <stb/stb_image.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "core/error.h"

namespace fdof {
namespace {

namespace fs = std::filesystem;

class ExrIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("fdof_exr_io_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path dir_;
};

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

// 3 x 2 file with every channel's values distinct and hard to hit by accident.
ExrFile multi_layer_file() {
  ExrFile file;
  file.width = 3;
  file.height = 2;
  const std::vector<std::string> names = {"R",   "G",   "B",   "A",        "Z",        "N.X",
                                          "N.Y", "N.Z", "albedo.R", "albedo.G", "albedo.B"};
  for (size_t c = 0; c < names.size(); ++c) {
    ExrChannel channel;
    channel.name = names[c];
    for (int i = 0; i < 6; ++i) {
      channel.values.push_back(float(c * 10 + i) / 3.0f + float(i) * 1e-7f - (c % 2 ? 1e6f : 0.0f));
    }
    file.channels.push_back(channel);
  }
  file.channels[0].values[1] = std::numeric_limits<float>::denorm_min();
  file.channels[1].values[2] = std::numeric_limits<float>::max();
  file.channels[2].values[3] = -std::numeric_limits<float>::min();
  file.attributes["fdof:version"] = std::string("0.1 \"quoted\"");
  file.attributes["fdof:exposure"] = 1.25f;
  file.attributes["fdof:focus_distance_m"] = 0.1;  // not representable as float
  file.attributes["fdof:samples_per_pixel"] = -42;
  return file;
}

std::string read_text(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_bytes(const std::string& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

std::string input_error_message(const std::string& p) {
  try {
    read_exr(p);
  } catch (const InputError& e) {
    return e.what();
  } catch (...) {
    return "<exception other than InputError>";
  }
  return "<no exception>";
}

TEST_F(ExrIoTest, MultiLayerRoundTripIsExact) {
  const ExrFile file = multi_layer_file();
  const std::string p = path("multi.exr");
  write_exr(p, file);
  EXPECT_EQ(listing(), std::vector<std::string>{"multi.exr"});  // no temporary left behind

  const ExrFile back = read_exr(p);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  ASSERT_EQ(back.channels.size(), file.channels.size());
  for (const ExrChannel& channel : file.channels) {
    const ExrChannel* read = back.find(channel.name);
    ASSERT_NE(read, nullptr) << channel.name;
    ASSERT_EQ(read->values.size(), 6u);
    for (size_t i = 0; i < 6; ++i) {
      EXPECT_TRUE(same_bits(read->values[i], channel.values[i]))
          << channel.name << "[" << i << "] " << read->values[i] << " vs " << channel.values[i];
    }
  }
  // Only the user's attributes come back, with their types.
  EXPECT_EQ(back.attributes, file.attributes);
  ASSERT_TRUE(std::holds_alternative<double>(back.attributes.at("fdof:focus_distance_m")));
  EXPECT_EQ(std::get<double>(back.attributes.at("fdof:focus_distance_m")), 0.1);
}

TEST_F(ExrIoTest, FileLayoutSeenByOpenExr) {
  const ExrFile file = multi_layer_file();
  const std::string p = path("layout.exr");
  write_exr(p, file);

  Imf::InputFile input(p.c_str());
  const Imf::Header& h = input.header();
  EXPECT_EQ(h.compression(), Imf::ZIP_COMPRESSION);
  EXPECT_EQ(h.lineOrder(), Imf::INCREASING_Y);
  EXPECT_EQ(h.dataWindow(), Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(2, 1)));
  EXPECT_EQ(h.displayWindow(), h.dataWindow());
  int count = 0;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it, ++count) {
    EXPECT_EQ(it.channel().type, Imf::FLOAT) << it.name();
  }
  EXPECT_EQ(count, 11);
  // Row 0 of our data is OpenEXR's y = 0 (top of the display window).
  std::vector<float> r(6);
  Imf::FrameBuffer fb;
  fb.insert("R", Imf::Slice(Imf::FLOAT, (char*)r.data(), sizeof(float), 3 * sizeof(float)));
  input.setFrameBuffer(fb);
  input.readPixels(0, 1);
  for (size_t i = 0; i < 6; ++i) EXPECT_TRUE(same_bits(r[i], file.channels[0].values[i])) << i;
}

TEST_F(ExrIoTest, NonFiniteValuesAreWrittenAsIs) {
  ExrFile file;
  file.width = 3;
  file.height = 1;
  file.channels.push_back({"Y",
                           {std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity()}});
  const std::string p = path("nonfinite.exr");
  ASSERT_NO_THROW(write_exr(p, file));
  const ExrFile back = read_exr(p);
  ASSERT_EQ(back.channels.size(), 1u);
  EXPECT_TRUE(std::isnan(back.channels[0].values[0]));
  EXPECT_EQ(back.channels[0].values[1], std::numeric_limits<float>::infinity());
  EXPECT_EQ(back.channels[0].values[2], -std::numeric_limits<float>::infinity());
}

TEST_F(ExrIoTest, ReadsHalfAndUintWithOffsetDataWindow) {
  const std::string p = path("half.exr");
  const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(15, 15));
  const Imath::Box2i data(Imath::V2i(5, -3), Imath::V2i(8, -2));  // 4 x 2, partly outside
  const int w = 4, h = 2;
  std::vector<half> y(w * h);
  std::vector<uint32_t> id(w * h);
  for (int i = 0; i < w * h; ++i) {
    y[i] = half(0.1f * float(i) - 0.3f);  // not exact in half: the reader must convert, not cast
    id[i] = 100000u + uint32_t(i) * 7u;
  }
  {
    Imf::Header header(display, data);
    header.channels().insert("Y", Imf::Channel(Imf::HALF));
    header.channels().insert("id", Imf::Channel(Imf::UINT));
    header.insert("gain", Imf::FloatAttribute(2.5f));
    header.insert("offset", Imf::V2fAttribute(Imath::V2f(1, 2)));  // unsupported type: ignored
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice::Make(Imf::HALF, y.data(), data));
    fb.insert("id", Imf::Slice::Make(Imf::UINT, id.data(), data));
    Imf::OutputFile out(p.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
  }
  const ExrFile back = read_exr(p);
  EXPECT_EQ(back.width, w);
  EXPECT_EQ(back.height, h);
  const ExrChannel* yc = back.find("Y");
  const ExrChannel* ic = back.find("id");
  ASSERT_TRUE(yc && ic);
  ASSERT_EQ(yc->values.size(), size_t(w * h));
  for (int i = 0; i < w * h; ++i) {
    EXPECT_EQ(yc->values[i], float(y[i])) << i;
    EXPECT_EQ(ic->values[i], float(id[i])) << i;
  }
  EXPECT_EQ(back.attributes.size(), 1u);
  EXPECT_EQ(back.attributes.at("gain"), ExrAttribute(2.5f));
}

TEST_F(ExrIoTest, ReadsTiledAndSubsampledFiles) {
  const int w = 6, h = 4;
  const std::string tiled = path("tiled.exr");
  std::vector<float> v(w * h);
  for (int i = 0; i < w * h; ++i) v[i] = float(i * i) - 3.5f;
  {
    Imf::Header header(w, h);
    header.channels().insert("V", Imf::Channel(Imf::FLOAT));
    header.setTileDescription(Imf::TileDescription(4, 4, Imf::ONE_LEVEL));
    Imf::FrameBuffer fb;
    fb.insert("V", Imf::Slice::Make(Imf::FLOAT, v.data(), header.dataWindow()));
    Imf::TiledOutputFile out(tiled.c_str(), header);
    out.setFrameBuffer(fb);
    out.writeTiles(0, out.numXTiles() - 1, 0, out.numYTiles() - 1);
  }
  const ExrFile t = read_exr(tiled);
  ASSERT_EQ(t.channels.size(), 1u);
  EXPECT_EQ(t.channels[0].values, v);
  EXPECT_TRUE(t.attributes.empty());

  // A 2 x 2 subsampled channel: every sample covers a 2 x 2 block of the result.
  const std::string sub = path("sub.exr");
  std::vector<float> s((w / 2) * (h / 2));
  for (size_t i = 0; i < s.size(); ++i) s[i] = 10.0f + float(i);
  {
    Imf::Header header(w, h);
    header.channels().insert("C", Imf::Channel(Imf::FLOAT, 2, 2));
    Imf::FrameBuffer fb;
    fb.insert("C", Imf::Slice::Make(Imf::FLOAT, s.data(), header.dataWindow(), 0, 0, 2, 2));
    Imf::OutputFile out(sub.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
  }
  const ExrFile c = read_exr(sub);
  ASSERT_EQ(c.channels.size(), 1u);
  ASSERT_EQ(c.channels[0].values.size(), size_t(w * h));
  for (int yy = 0; yy < h; ++yy) {
    for (int xx = 0; xx < w; ++xx) {
      EXPECT_EQ(c.channels[0].values[yy * w + xx], s[(yy / 2) * (w / 2) + xx / 2]) << xx << "," << yy;
    }
  }
}

TEST_F(ExrIoTest, BadInputsGiveInputErrorNamingThePath) {
  const std::string missing = path("missing.exr");
  EXPECT_NE(input_error_message(missing).find(missing), std::string::npos)
      << input_error_message(missing);

  const std::string text = path("text.exr");
  write_bytes(text, "this is not an OpenEXR file\n");
  EXPECT_NE(input_error_message(text).find(text), std::string::npos) << input_error_message(text);

  const std::string empty = path("empty.exr");
  write_bytes(empty, "");
  EXPECT_NE(input_error_message(empty).find(empty), std::string::npos) << input_error_message(empty);

  const std::string directory = path("adir.exr");
  fs::create_directory(directory);
  EXPECT_NE(input_error_message(directory).find(directory), std::string::npos)
      << input_error_message(directory);
}

TEST_F(ExrIoTest, TruncatedFileGivesInputError) {
  // Big and noisy enough that the pixel data spans many ZIP blocks, so half the file keeps a
  // valid header and offset table but loses chunks.
  ExrFile file;
  file.width = file.height = 64;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (const char* name : {"R", "G", "B"}) {
    ExrChannel c{name, std::vector<float>(64 * 64)};
    for (float& x : c.values) x = u(rng);
    file.channels.push_back(std::move(c));
  }
  const std::string good = path("good.exr");
  write_exr(good, file);
  const std::string bytes = read_text(good);
  ASSERT_GT(bytes.size(), 20000u);

  const std::string half_file = path("half.exr");
  write_bytes(half_file, bytes.substr(0, bytes.size() / 2));
  const std::string m1 = input_error_message(half_file);
  EXPECT_NE(m1.find(half_file), std::string::npos) << m1;

  const std::string header_only = path("header_cut.exr");
  write_bytes(header_only, bytes.substr(0, 100));
  const std::string m2 = input_error_message(header_only);
  EXPECT_NE(m2.find(header_only), std::string::npos) << m2;
}

TEST_F(ExrIoTest, InvalidFilesAreRejectedBeforeWriting) {
  const std::string p = path("bad.exr");
  auto message = [&](const ExrFile& f) -> std::string {
    try {
      write_exr(p, f);
    } catch (const InputError& e) {
      return e.what();
    }
    return "<no exception>";
  };
  ExrFile f;
  f.width = 0;
  f.height = 2;
  EXPECT_NE(message(f).find(p), std::string::npos);

  f.width = 2;
  f.channels.clear();
  EXPECT_NE(message(f).find(p + ": no channels"), std::string::npos) << message(f);

  f = multi_layer_file();
  f.channels[1].values.pop_back();
  EXPECT_NE(message(f).find(p + ": channel G: "), std::string::npos) << message(f);

  f = multi_layer_file();
  f.channels[2].name = "R";
  EXPECT_NE(message(f).find(p + ": channel R: duplicate"), std::string::npos) << message(f);

  f = multi_layer_file();
  f.channels[2].name = "";
  EXPECT_NE(message(f).find("empty channel name"), std::string::npos) << message(f);

  f = multi_layer_file();
  f.attributes["compression"] = std::string("none");
  EXPECT_NE(message(f).find("attribute compression"), std::string::npos) << message(f);

  EXPECT_TRUE(listing().empty());
}

TEST_F(ExrIoTest, MissingDirectoryThrowsAndLeavesNoFile) {
  const std::string p = path("no/such/dir/out.exr");
  try {
    write_exr(p, multi_layer_file());
    FAIL() << "no exception";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(p, 0), 0u) << m;
    EXPECT_NE(m.find(std::strerror(ENOENT)), std::string::npos) << m;
  }
  const std::string png = path("no/out.png");
  EXPECT_THROW(write_png_tonemapped(png, Image(2, 2, 3, 0.5f)), InputError);
  EXPECT_TRUE(listing().empty());
}

TEST_F(ExrIoTest, ExceptionMidWriteLeavesNothing) {
  const std::string p = path("target.bin");
  std::string temp_seen;
  try {
    write_atomically(p, [&](const std::string& temp) {
      temp_seen = temp;
      write_bytes(temp, "partial");
      ASSERT_TRUE(fs::exists(temp));
      throw std::runtime_error("boom");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "boom");  // rethrown unchanged
  }
  EXPECT_FALSE(temp_seen.empty());
  EXPECT_TRUE(listing().empty());
}

TEST_F(ExrIoTest, ExistingTargetIsReplacedOnlyOnSuccess) {
  const std::string p = path("image.exr");
  ExrFile a;
  a.width = 2;
  a.height = 1;
  a.channels.push_back({"Y", {1.0f, 2.0f}});
  ExrFile b = a;
  b.channels[0].values = {3.0f, 4.0f};
  write_exr(p, a);

  ExrFile invalid = b;
  invalid.channels[0].values.push_back(5.0f);
  EXPECT_THROW(write_exr(p, invalid), InputError);
  EXPECT_EQ(read_exr(p).channels[0].values, a.channels[0].values);

  // B is completely written to the temporary, then the write fails before the rename.
  EXPECT_THROW(write_atomically(p,
                                [&](const std::string& temp) {
                                  write_exr(temp, b);
                                  throw std::runtime_error("late failure");
                                }),
               std::runtime_error);
  EXPECT_EQ(read_exr(p).channels[0].values, a.channels[0].values);
  EXPECT_EQ(listing(), std::vector<std::string>{"image.exr"});

  write_exr(p, b);
  EXPECT_EQ(read_exr(p).channels[0].values, b.channels[0].values);
  EXPECT_EQ(listing(), std::vector<std::string>{"image.exr"});
}

TEST_F(ExrIoTest, OutputsThatAreNotFilesAreRefusedAndKept) {
  ExrFile a;
  a.width = 2;
  a.height = 1;
  a.channels.push_back({"Y", {1.0f, 2.0f}});
  // A FIFO stands for every special file: a device (/dev/null, run as root) was replaced by
  // the rename with a plain file.
  ASSERT_EQ(::mkfifo(path("pipe.exr").c_str(), 0600), 0);
  try {
    write_exr(path("pipe.exr"), a);
    ADD_FAILURE() << "a FIFO was written over";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pipe.exr: is a FIFO, not a file"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_fifo(dir_ / "pipe.exr"));
  EXPECT_EQ(listing(), std::vector<std::string>{"pipe.exr"});
  EXPECT_NE(output_refusal("/dev/null").find("character device"), std::string::npos);
  EXPECT_NE(output_refusal(dir_.string()).find("is a folder"), std::string::npos);
  EXPECT_EQ(output_refusal(path("absent.exr")), "");
  // A symbolic link is replaced, not followed (the file it led to is left alone).
  write_exr(path("target.exr"), a);
  fs::create_symlink("target.exr", dir_ / "link.exr");
  EXPECT_EQ(output_refusal(path("link.exr")), "");
  ExrFile b = a;
  b.channels[0].values = {3.0f, 4.0f};
  write_exr(path("link.exr"), b);
  EXPECT_FALSE(fs::is_symlink(dir_ / "link.exr"));
  EXPECT_EQ(read_exr(path("target.exr")).channels[0].values, a.channels[0].values);
  EXPECT_EQ(read_exr(path("link.exr")).channels[0].values, b.channels[0].values);
}

TEST_F(ExrIoTest, TemporaryPathsAndCommitErrors) {
  const std::string p = path("frame.exr");
  const std::string t1 = temporary_path_for(p);
  const std::string t2 = temporary_path_for(p);
  EXPECT_NE(t1, t2);
  const std::string prefix = (dir_ / ".frame.exr.tmp-").string() + std::to_string(::getpid()) + "-";
  EXPECT_EQ(t1.rfind(prefix, 0), 0u) << t1;
  EXPECT_EQ(fs::path(t1).parent_path(), dir_);
  const std::string bare = temporary_path_for("x.png");
  EXPECT_EQ(bare.rfind(".x.png.tmp-", 0), 0u) << bare;

  try {
    commit_temporary(t1, p);  // t1 was never created
    FAIL() << "no exception";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(p, 0), 0u) << m;
    EXPECT_NE(m.find(std::strerror(ENOENT)), std::string::npos) << m;
  }
  EXPECT_NO_THROW(discard_temporary(t1));
}

TEST_F(ExrIoTest, AddImageAndFind) {
  Image image(2, 1, 3);
  for (int x = 0; x < 2; ++x)
    for (int c = 0; c < 3; ++c) image.at(x, 0, c) = float(10 * x + c);
  ExrFile file;
  file.add_image(image, {"R", "G", "B"});
  EXPECT_EQ(file.width, 2);
  EXPECT_EQ(file.height, 1);
  ASSERT_NE(file.find("G"), nullptr);
  EXPECT_EQ(file.find("G")->values, (std::vector<float>{1.0f, 11.0f}));
  EXPECT_EQ(file.find("B")->values, (std::vector<float>{2.0f, 12.0f}));
  EXPECT_EQ(file.find("A"), nullptr);
  file.add_image(Image(2, 1, 1, 7.0f), {"Z"});
  EXPECT_EQ(file.find("Z")->values, (std::vector<float>{7.0f, 7.0f}));
  EXPECT_THROW(file.add_image(Image(3, 1, 1), {"W"}), std::invalid_argument);
  EXPECT_THROW(file.add_image(Image(2, 1, 2), {"W"}), std::invalid_argument);
}

struct Png {
  int width = 0, height = 0, channels = 0;
  std::vector<unsigned char> bytes;
};

Png load_png(const std::string& p) {
  Png png;
  unsigned char* data = stbi_load(p.c_str(), &png.width, &png.height, &png.channels, 0);
  if (data) {
    png.bytes.assign(data, data + size_t(png.width) * png.height * png.channels);
    stbi_image_free(data);
  }
  return png;
}

TEST_F(ExrIoTest, TonemappedPngEncodesSrgb) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  Image image(4, 2, 3);
  const float values[8][3] = {{0.5f, 0.5f, 0.5f}, {0.18f, 0.0f, 1.0f},   {nan, inf, -inf},
                              {2.0f, -1.0f, 0.002f}, {0.25f, 0.25f, 0.25f}, {0, 0, 0},
                              {0, 0, 0},          {0, 0, 0}};
  for (int i = 0; i < 8; ++i)
    for (int c = 0; c < 3; ++c) image.at(i % 4, i / 4, c) = values[i][c];
  const std::string p = path("tm.png");
  write_png_tonemapped(p, image);
  const Png png = load_png(p);
  ASSERT_EQ(png.width, 4);
  ASSERT_EQ(png.height, 2);
  ASSERT_EQ(png.channels, 3);
  // 0.5 -> 0.7354 -> 187.5 -> 188; 18% grey -> 118; 0.002 is on the linear segment: 6.59 -> 7.
  const int expected[8][3] = {{188, 188, 188}, {118, 0, 255}, {0, 0, 0}, {255, 0, 7},
                              {137, 137, 137}, {0, 0, 0},     {0, 0, 0}, {0, 0, 0}};
  for (int i = 0; i < 8; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(int(png.bytes[i * 3 + c]), expected[i][c]) << i << "," << c;
  EXPECT_EQ(listing(), std::vector<std::string>{"tm.png"});
}

TEST_F(ExrIoTest, ExposureScalesBeforeEncoding) {
  // Scaling after encoding would give 2 * 137 -> 255, not 188.
  const std::string p = path("exposure.png");
  write_png_tonemapped(p, Image(1, 1, 3, 0.25f), 1.0f);
  EXPECT_EQ(load_png(p).bytes, (std::vector<unsigned char>{188, 188, 188}));
  write_png_tonemapped(p, Image(1, 1, 3, 1.0f), -1.0f);
  EXPECT_EQ(load_png(p).bytes, (std::vector<unsigned char>{188, 188, 188}));
  write_png_tonemapped(p, Image(1, 1, 3, 0.125f), 2.0f);
  EXPECT_EQ(load_png(p).bytes, (std::vector<unsigned char>{188, 188, 188}));
}

TEST_F(ExrIoTest, PngChannelCounts) {
  Image rgba(2, 1, 4);
  rgba.at(0, 0, 0) = 1.0f;
  rgba.at(1, 0, 2) = 0.5f;
  rgba.at(0, 0, 3) = 0.0f;  // alpha must not reach the file
  rgba.at(1, 0, 3) = 0.5f;
  const std::string p4 = path("rgba.png");
  write_png_tonemapped(p4, rgba);
  const Png a = load_png(p4);
  EXPECT_EQ(a.channels, 3);
  EXPECT_EQ(a.bytes, (std::vector<unsigned char>{255, 0, 0, 0, 0, 188}));

  Image grey(1, 2, 1);
  grey.at(0, 0, 0) = 0.5f;  // row 0 is the top row of the PNG
  const std::string p1 = path("grey.png");
  write_png_tonemapped(p1, grey);
  const Png g = load_png(p1);
  EXPECT_EQ(g.channels, 1);
  EXPECT_EQ(g.width, 1);
  EXPECT_EQ(g.height, 2);
  EXPECT_EQ(g.bytes, (std::vector<unsigned char>{188, 0}));

  EXPECT_THROW(write_png_tonemapped(path("e.png"), Image()), InputError);
}

TEST_F(ExrIoTest, PngBytesAreWrittenVerbatim) {
  std::vector<unsigned char> bytes(3 * 2 * 4);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<unsigned char>(i * 11 + 3);
  const std::string p = path("bytes.png");
  write_png_bytes(p, 3, 2, 4, bytes.data());
  const Png png = load_png(p);
  EXPECT_EQ(png.width, 3);
  EXPECT_EQ(png.height, 2);
  EXPECT_EQ(png.channels, 4);
  EXPECT_EQ(png.bytes, bytes);
  EXPECT_THROW(write_png_bytes(path("a.png"), 0, 2, 3, bytes.data()), InputError);
  EXPECT_THROW(write_png_bytes(path("b.png"), 3, 2, 5, bytes.data()), InputError);
  EXPECT_THROW(write_png_bytes(path("c.png"), 3, 2, 3, nullptr), InputError);
  EXPECT_EQ(listing(), std::vector<std::string>{"bytes.png"});
}

TEST_F(ExrIoTest, ExrheaderListsChannelsAndAttributes) {
  if (std::system("command -v exrheader >/dev/null 2>&1") != 0) GTEST_SKIP() << "no exrheader";
  const std::string p = path("header.exr");
  write_exr(p, multi_layer_file());
  const std::string out = path("header.txt");
  ASSERT_EQ(std::system(("exrheader '" + p + "' > '" + out + "' 2>&1").c_str()), 0);
  const std::string text = read_text(out);
  for (const char* channel : {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z", "albedo.R", "albedo.G",
                              "albedo.B"}) {
    EXPECT_NE(text.find(std::string("\n    ") + channel + ", 32-bit floating-point"),
              std::string::npos)
        << channel << "\n" << text;
  }
  EXPECT_NE(text.find("compression (type compression): zip"), std::string::npos) << text;
  EXPECT_NE(text.find("fdof:version (type string): \"0.1 \"quoted\"\""), std::string::npos) << text;
  EXPECT_NE(text.find("fdof:exposure (type float): 1.25"), std::string::npos) << text;
  EXPECT_NE(text.find("fdof:focus_distance_m (type double): 0.1"), std::string::npos) << text;
  EXPECT_NE(text.find("fdof:samples_per_pixel (type int): -42"), std::string::npos) << text;
}

}  // namespace
}  // namespace fdof
