// Tests of vis/image_io.h against independent references: files written by
// numpy and assembled byte by byte in Python (tests/data/images/make_reference.py),
// a brute-force binary16 rounding, Imath::half, hand-computed binvox runs and
// matplotlib's viridis endpoints.
#include "vis/image_io.h"

#include <Imath/half.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "geom/file_util.h"
#include "test_files.h"
#include "test_names.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using geom::Error;
using testing_files::TempDir;
using vis::ExrCompression;

uint32_t float_bits(float f) { return std::bit_cast<uint32_t>(f); }

// ---------------------------------------------------------------- binary16 reference

double half_value(uint16_t h) {
  const int e = (h >> 10) & 31, m = h & 1023;
  double v = e == 0    ? std::ldexp(double(m), -24)
             : e == 31 ? (m ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity())
                       : std::ldexp(double(1024 + m), e - 25);
  return (h & 0x8000) ? -v : v;
}

// Nearest binary16 by bisection over the ordered positive patterns, ties to
// the even pattern; the pattern after 0x7bff (65504) counts as 65536 = inf.
uint16_t reference_half(float f) {
  if (std::isnan(f)) return 0x7e00;
  const uint16_t sign = std::signbit(f) ? 0x8000 : 0;
  const double a = std::fabs(double(f));
  auto val = [](uint32_t h) { return h == 0x7c00 ? 65536.0 : half_value(uint16_t(h)); };
  if (a >= 65536.0) return sign | 0x7c00;
  uint32_t lo = 0, hi = 0x7c00;  // val(lo) <= a < val(hi)
  while (hi - lo > 1) {
    uint32_t mid = (lo + hi) / 2;
    (val(mid) <= a ? lo : hi) = mid;
  }
  const double d0 = a - val(lo), d1 = val(hi) - a;
  uint32_t h = d0 < d1 ? lo : d1 < d0 ? hi : (lo % 2 == 0 ? lo : hi);
  return uint16_t(sign | h);
}

// ---------------------------------------------------------------- EXR

std::vector<uint32_t> uint_patterns(size_t n, uint64_t seed) {
  std::vector<uint32_t> v = {0u, 0xFFFFFFFFu, 0x80000000u, 0x7FFFFFFFu, 0xFFFFFFFEu, 1u, 0xDEADBEEFu};
  for (int b = 0; b < 32; ++b) v.push_back(1u << b);
  for (int b = 0; b < 32; ++b) v.push_back(~(1u << b));
  std::mt19937_64 rng(seed);
  while (v.size() < n) v.push_back(uint32_t(rng()));
  v.resize(n);
  return v;
}

TEST(ExrTest, UintAndFloatRoundTripBitExact) {
  for (ExrCompression comp : {ExrCompression::kNone, ExrCompression::kZip, ExrCompression::kPiz}) {
    SCOPED_TRACE(int(comp));
    vis::Image img;
    img.width = 37;
    img.height = 23;
    img.channels.reserve(3);  // add_channel's references stay valid
    const size_t n = 37 * 23;
    vis::ImageChannel& a = img.add_channel("A", vis::PixelType::kUint);
    a.u = uint_patterns(n, 1);
    vis::ImageChannel& b = img.add_channel("B", vis::PixelType::kUint);
    b.u = uint_patterns(n, 2);
    std::reverse(b.u.begin(), b.u.end());
    vis::ImageChannel& f = img.add_channel("F", vis::PixelType::kFloat);
    std::mt19937_64 rng(3);
    const float specials[] = {0.0f,
                              -0.0f,
                              1.0f,
                              -1.0f,
                              std::numeric_limits<float>::infinity(),
                              -std::numeric_limits<float>::infinity(),
                              std::numeric_limits<float>::denorm_min(),
                              std::numeric_limits<float>::max(),
                              std::bit_cast<float>(0x7fc01234u)};
    for (size_t i = 0; i < n; ++i)
      f.f[i] = i < std::size(specials) ? specials[i] : std::bit_cast<float>(uint32_t(rng()));
    auto bytes = vis::encode_exr(img, {comp});
    ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
    auto back = vis::decode_exr(*bytes, "mem.exr");
    ASSERT_TRUE(back.is_ok()) << back.status().to_string();
    EXPECT_EQ(back->width, 37);
    EXPECT_EQ(back->height, 23);
    ASSERT_EQ(back->channels.size(), 3u);
    ASSERT_NE(back->find("A"), nullptr);
    EXPECT_EQ(back->find("A")->type, vis::PixelType::kUint);
    EXPECT_EQ(back->find("A")->u, a.u);
    EXPECT_EQ(back->find("B")->u, b.u);
    const vis::ImageChannel* g = back->find("F");
    ASSERT_NE(g, nullptr);
    EXPECT_EQ(g->type, vis::PixelType::kFloat);
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(float_bits(g->f[i]), float_bits(f.f[i])) << i;
  }
}

TEST(ExrTest, WriteAndReadFile) {
  TempDir tmp;
  vis::Image img;
  img.width = 4;
  img.height = 3;
  vis::ImageChannel& c = img.add_channel("S0", vis::PixelType::kUint);
  c.u = uint_patterns(12, 9);
  const std::string path = tmp.file("x.exr");
  ASSERT_TRUE(vis::write_exr(path, img).is_ok());
  auto back = vis::read_exr(path);
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  EXPECT_EQ(back->find("S0")->u, c.u);
  // A failed write leaves nothing behind.
  geom::Status s = vis::write_exr(tmp.file("no/such/dir/y.exr"), img);
  EXPECT_EQ(s.error(), Error::kIo);
  EXPECT_FALSE(fs::exists(tmp.file("no/such/dir/y.exr")));
}

TEST(ExrTest, HalfEveryBitPatternRoundTrips) {
  vis::Image img;
  img.width = 256;
  img.height = 256;
  vis::ImageChannel& h = img.add_channel("H", vis::PixelType::kHalf);
  for (uint32_t p = 0; p < 65536; ++p) h.f[p] = float(half_value(uint16_t(p)));
  for (ExrCompression comp : {ExrCompression::kNone, ExrCompression::kZip}) {
    auto bytes = vis::encode_exr(img, {comp});
    ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
    auto back = vis::decode_exr(*bytes, "mem.exr");
    ASSERT_TRUE(back.is_ok()) << back.status().to_string();
    const vis::ImageChannel* g = back->find("H");
    ASSERT_NE(g, nullptr);
    EXPECT_EQ(g->type, vis::PixelType::kHalf);
    for (uint32_t p = 0; p < 65536; ++p) {
      if (std::isnan(h.f[p])) ASSERT_TRUE(std::isnan(g->f[p])) << p;
      else ASSERT_EQ(float_bits(g->f[p]), float_bits(h.f[p])) << std::hex << p;
    }
  }
}

TEST(ExrTest, HalfRoundingMatchesReferenceAndImath) {
  std::vector<float> v = {
      1.0f + 0x1p-11f, 1.0f + 3 * 0x1p-11f, 65504.0f, 65519.99f, 65520.0f,    1e9f,  0x1p-25f, 0x1.8p-25f,
      0x1p-26f,        3 * 0x1p-25f,        1e-8f,    -2.5e-5f,  1.0f / 3.0f, -0.1f, 0.0f,     -0.0f,
      6.1035156e-5f,   6.097555e-5f};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-70000.0f, 70000.0f);
  std::uniform_real_distribution<float> e(-30.0f, 17.0f);
  while (v.size() < 4096) v.push_back(v.size() % 2 ? u(rng) : std::exp2(e(rng)) * (rng() % 2 ? 1.0f : -1.0f));
  vis::Image img;
  img.width = 64;
  img.height = 64;
  img.add_channel("H", vis::PixelType::kHalf).f = v;
  auto bytes = vis::encode_exr(img);
  ASSERT_TRUE(bytes.is_ok());
  auto back = vis::decode_exr(*bytes, "mem.exr");
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  const std::vector<float>& got = back->find("H")->f;
  for (size_t i = 0; i < v.size(); ++i) {
    SCOPED_TRACE(v[i]);
    const float want = float(half_value(reference_half(v[i])));
    ASSERT_EQ(float_bits(got[i]), float_bits(want));
    ASSERT_EQ(float_bits(got[i]), float_bits(float(half(v[i]))));
  }
  EXPECT_EQ(got[0], 1.0f);                 // tie, to even
  EXPECT_EQ(got[1], 1.0f + 4 * 0x1p-11f);  // tie, to even (up)
  EXPECT_TRUE(std::isinf(got[4]));         // 65520 rounds to infinity
  EXPECT_EQ(got[12], 0.333251953125f);     // 0x3555
}

TEST(ExrTest, ReadsHandBuiltReferenceFile) {
  auto img = vis::read_exr(testing_paths::data("images/ref_3x2_none.exr"));
  ASSERT_TRUE(img.is_ok()) << img.status().to_string();
  EXPECT_EQ(img->width, 3);
  EXPECT_EQ(img->height, 2);
  ASSERT_EQ(img->channels.size(), 3u);
  EXPECT_EQ(img->channels[0].name, "H");
  EXPECT_EQ(img->channels[1].name, "S0");
  EXPECT_EQ(img->channels[2].name, "V");
  // The values make_reference.py wrote, row 0 first.
  const std::vector<float> h = {0.5f, -1.0f, 65504.0f, 0x1p-24f, 0.333251953125f, 0.0f};
  const std::vector<uint32_t> s0 = {0, 0xFFFFFFFF, 0x80000000, 1, 0xDEADBEEF, 0x12345678};
  const std::vector<float> v = {0.0f, 1.0f, -2.5f, 0.25f, 1e30f, -0.0f};
  EXPECT_EQ(img->channels[0].type, vis::PixelType::kHalf);
  EXPECT_EQ(img->channels[0].f, h);
  EXPECT_EQ(img->channels[1].type, vis::PixelType::kUint);
  EXPECT_EQ(img->channels[1].u, s0);
  EXPECT_EQ(img->channels[2].type, vis::PixelType::kFloat);
  EXPECT_EQ(img->channels[2].f, v);
  EXPECT_TRUE(std::signbit(img->channels[2].f[5]));
}

TEST(ExrTest, ReadsOffsetWindowAndTiledReferenceFiles) {
  auto win = vis::read_exr(testing_paths::data("images/ref_window_3x2.exr"));
  ASSERT_TRUE(win.is_ok()) << win.status().to_string();
  EXPECT_EQ(win->width, 3);
  EXPECT_EQ(win->height, 2);
  EXPECT_EQ(win->find("Y")->f, (std::vector<float>{0, 1, 2, 10, 11, 12}));

  auto tiled = vis::read_exr(testing_paths::data("images/ref_tiled_5x3.exr"));
  ASSERT_TRUE(tiled.is_ok()) << tiled.status().to_string();
  EXPECT_EQ(tiled->width, 5);
  EXPECT_EQ(tiled->height, 3);
  const vis::ImageChannel* s0 = tiled->find("S0");
  ASSERT_NE(s0, nullptr);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) EXPECT_EQ(s0->u[size_t(y * 5 + x)], uint32_t(100 * y + x)) << x << "," << y;
}

TEST(ExrTest, ResourceLimitBeforeAllocation) {
  const std::string path = testing_paths::data("images/ref_3x2_none.exr");
  vis::ExrReadOptions o;
  o.max_pixels = 5;
  EXPECT_EQ(vis::read_exr(path, o).status().error(), Error::kResourceLimit);
  o.max_pixels = 6;
  o.max_bytes = 6 * 3 * 4 - 1;
  EXPECT_EQ(vis::read_exr(path, o).status().error(), Error::kResourceLimit);
  o.max_bytes = 6 * 3 * 4;
  EXPECT_TRUE(vis::read_exr(path, o).is_ok());
}

TEST(ExrTest, InvalidImagesAreRefused) {
  vis::Image img;
  EXPECT_EQ(vis::encode_exr(img).status().error(), Error::kInvalidArgument);  // 0x0
  img.width = 2;
  img.height = 2;
  EXPECT_EQ(vis::encode_exr(img).status().error(), Error::kInvalidArgument);  // no channel
  img.add_channel("A", vis::PixelType::kFloat);
  img.add_channel("A", vis::PixelType::kUint);
  EXPECT_EQ(vis::encode_exr(img).status().error(), Error::kInvalidArgument);  // repeated
  img.channels[1].name = "B";
  img.channels[1].u.pop_back();
  EXPECT_EQ(vis::encode_exr(img).status().error(), Error::kInvalidArgument);  // size
  img.channels[1].u.push_back(0);
  EXPECT_TRUE(vis::encode_exr(img).is_ok());
}

// ---------------------------------------------------------------- slicemaps

TEST(SlicemapExrTest, ChannelLayoutAndRoundTrip) {
  const int sizes[][2] = {{1, 1}, {5, 3}, {7, 11}};
  for (int wpc : {1, 2, 3, 6}) {
    for (auto [w, h] : sizes) {
      SCOPED_TRACE(std::to_string(wpc) + " words, " + std::to_string(w) + "x" + std::to_string(h));
      std::mt19937_64 rng(static_cast<uint64_t>(wpc * 1000 + w * 10 + h));
      std::vector<uint64_t> bits(static_cast<size_t>(w * h * wpc));
      for (uint64_t& b : bits) b = rng();
      if (!bits.empty()) bits[0] = 0x8000000000000001ull;
      auto bytes = vis::encode_slicemap_exr(w, h, wpc, bits.data());
      ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
      // Check the SPEC layout directly on the raw image: bit b of channel c is cell 32c + b.
      auto raw = vis::decode_exr(*bytes, "mem.exr");
      ASSERT_TRUE(raw.is_ok());
      ASSERT_EQ(raw->channels.size(), size_t(2 * wpc));
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int cell = 0; cell < 64 * wpc; ++cell) {
            const size_t p = size_t(y * w + x);
            const bool want = (bits[p * size_t(wpc) + size_t(cell / 64)] >> (cell % 64)) & 1;
            std::string name = "S";  // appended: GCC 12 warns falsely (-Wrestrict) on "S" + to_string
            name += std::to_string(cell / 32);
            const vis::ImageChannel* ch = raw->find(name);
            ASSERT_NE(ch, nullptr);
            ASSERT_EQ(ch->type, vis::PixelType::kUint);
            ASSERT_EQ(bool((ch->u[p] >> (cell % 32)) & 1), want) << x << "," << y << " cell " << cell;
          }
      auto back = vis::decode_slicemap_exr(*bytes, "mem.exr");
      ASSERT_TRUE(back.is_ok()) << back.status().to_string();
      EXPECT_EQ(back->width, w);
      EXPECT_EQ(back->height, h);
      EXPECT_EQ(back->words_per_column, wpc);
      EXPECT_EQ(back->bits, bits);
    }
  }
}

TEST(SlicemapExrTest, OddChannelCountAndPrefix) {
  TempDir tmp;
  const int w = 3, h = 2, wpc = 2;
  std::mt19937_64 rng(5);
  std::vector<uint64_t> bits(static_cast<size_t>(w * h * wpc));
  for (size_t i = 0; i < bits.size(); ++i) bits[i] = i % 2 ? (rng() & 0xFFFFFFFFull) : rng();
  vis::SlicemapExrOptions o;
  o.num_channels = 3;  // a depth of 96 cells
  o.prefix = "M";
  o.exr.compression = ExrCompression::kNone;
  const std::string path = tmp.file("m.exr");
  ASSERT_TRUE(vis::write_slicemap_exr(path, w, h, wpc, bits.data(), o).is_ok());
  auto raw = vis::read_exr(path);
  ASSERT_TRUE(raw.is_ok());
  EXPECT_EQ(raw->channels.size(), 3u);
  EXPECT_EQ(raw->find("M3"), nullptr);
  auto back = vis::read_slicemap_exr(path, "M");
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  EXPECT_EQ(back->words_per_column, 2);
  EXPECT_EQ(back->bits, bits);
  EXPECT_EQ(vis::read_slicemap_exr(path).status().error(), Error::kBadInput);  // no S0
  bits[1] |= 1ull << 40;                                                       // a bit in the dropped half
  EXPECT_EQ(vis::encode_slicemap_exr(w, h, wpc, bits.data(), o).status().error(), Error::kInvalidArgument);
  o.num_channels = 5;
  EXPECT_EQ(vis::encode_slicemap_exr(w, h, wpc, bits.data(), o).status().error(), Error::kInvalidArgument);
}

TEST(SlicemapExrTest, MissingOrNonUintChannelIsBadInput) {
  vis::Image img;
  img.width = 2;
  img.height = 1;
  img.add_channel("S0", vis::PixelType::kUint);
  img.add_channel("S2", vis::PixelType::kUint);
  auto bytes = vis::encode_exr(img);
  ASSERT_TRUE(bytes.is_ok());
  auto r = vis::decode_slicemap_exr(*bytes, "gap.exr");
  EXPECT_EQ(r.status().error(), Error::kBadInput);
  EXPECT_NE(r.status().message().find("'S1' is missing"), std::string::npos) << r.status().message();
  img.channels[1].name = "S1";
  img.channels[1].type = vis::PixelType::kFloat;
  img.channels[1].u.clear();
  img.channels[1].f.assign(2, 0.0f);
  bytes = vis::encode_exr(img);
  ASSERT_TRUE(bytes.is_ok());
  EXPECT_EQ(vis::decode_slicemap_exr(*bytes, "float.exr").status().error(), Error::kBadInput);
}

// ---------------------------------------------------------------- PNG

TEST(PngTest, EightBitRoundTripEveryChannelCount) {
  for (int ch = 1; ch <= 4; ++ch) {
    SCOPED_TRACE(ch);
    vis::PngImage img;
    img.width = 13;
    img.height = 7;
    img.channels = ch;
    std::mt19937_64 rng(static_cast<uint64_t>(ch));
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < 13 * 7 * ch; ++i) img.pixels.push_back(u(rng));
    // Row/column placement check: a distinct value in the top-left and bottom-right.
    img.pixels[0] = 1.0f;
    img.pixels.back() = 0.0f;
    auto bytes = vis::encode_png(img);
    ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
    auto back = vis::decode_png(*bytes, "mem.png");
    ASSERT_TRUE(back.is_ok()) << back.status().to_string();
    EXPECT_EQ(back->width, 13);
    EXPECT_EQ(back->height, 7);
    EXPECT_EQ(back->channels, ch);
    ASSERT_EQ(back->pixels.size(), img.pixels.size());
    for (size_t i = 0; i < img.pixels.size(); ++i) {
      ASSERT_LE(std::fabs(back->pixels[i] - img.pixels[i]), 0.5f / 255.0f + 1e-6f) << i;
      ASSERT_EQ(std::lround(back->pixels[i] * 255.0f), std::lround(std::floor(img.pixels[i] * 255.0 + 0.5))) << i;
    }
  }
}

TEST(PngTest, ClampingAndNaN) {
  vis::PngImage img;
  img.width = 6;
  img.height = 1;
  img.pixels = {
      -1.0f, 2.0f, std::nanf(""), std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
      0.5f};
  auto bytes = vis::encode_png(img);
  ASSERT_TRUE(bytes.is_ok());
  auto back = vis::decode_png(*bytes, "mem.png");
  ASSERT_TRUE(back.is_ok());
  const std::vector<float> want = {0.0f, 1.0f, 0.0f, 1.0f, 0.0f, float(128 / 255.0)};
  EXPECT_EQ(back->pixels, want);
}

TEST(PngTest, ReadsHandBuiltReferenceFiles) {
  auto g = vis::read_png(testing_paths::data("images/ref_grey16_3x2.png"));
  ASSERT_TRUE(g.is_ok()) << g.status().to_string();
  EXPECT_EQ(g->width, 3);
  EXPECT_EQ(g->height, 2);
  EXPECT_EQ(g->channels, 1);
  const int g16[] = {0, 1, 256, 32768, 65534, 65535};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(g->pixels[size_t(i)], float(g16[i] / 65535.0)) << i;

  auto c = vis::read_png(testing_paths::data("images/ref_rgba8_2x2.png"));
  ASSERT_TRUE(c.is_ok()) << c.status().to_string();
  EXPECT_EQ(c->channels, 4);
  const int rgba[] = {10, 20, 30, 255, 0, 0, 0, 0, 255, 255, 255, 128, 1, 2, 3, 4};
  for (int i = 0; i < 16; ++i) EXPECT_EQ(c->pixels[size_t(i)], float(rgba[i] / 255.0)) << i;

  auto p = vis::read_png(testing_paths::data("images/ref_palette2_4x1.png"));
  ASSERT_TRUE(p.is_ok()) << p.status().to_string();
  EXPECT_EQ(p->width, 4);
  EXPECT_EQ(p->channels, 4);  // palette with tRNS → RGBA
  const int pal[] = {255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 255, 0, 255, 0, 128};
  for (int i = 0; i < 16; ++i) EXPECT_EQ(p->pixels[size_t(i)], float(pal[i] / 255.0)) << i;
}

TEST(PngTest, FalseColourUsesViridis) {
  const auto& t = vis::colormap_table(vis::Colormap::kViridis);
  // matplotlib's _viridis_data[0], [128] and [255], times 255, rounded.
  EXPECT_EQ(t[0], (std::array<uint8_t, 3>{68, 1, 84}));
  EXPECT_EQ(t[128], (std::array<uint8_t, 3>{33, 145, 140}));
  EXPECT_EQ(t[255], (std::array<uint8_t, 3>{253, 231, 37}));
  for (int i = 1; i < 256; ++i) EXPECT_GE(t[size_t(i)][1], t[size_t(i - 1)][1]) << i;  // green rises throughout

  const std::vector<float> v = {0.0f, 1.0f, 0.5f, std::nanf(""), -5.0f, 7.0f};
  auto bytes = vis::encode_false_color_png(3, 2, v);
  ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
  auto back = vis::decode_png(*bytes, "fc.png");
  ASSERT_TRUE(back.is_ok());
  ASSERT_EQ(back->channels, 3);
  const std::array<uint8_t, 3> want[] = {t[0], t[255], t[128], {255, 0, 255}, t[0], t[255]};
  for (size_t i = 0; i < 6; ++i)
    for (size_t k = 0; k < 3; ++k) EXPECT_EQ(std::lround(back->pixels[i * 3 + k] * 255.0f), want[i][k]) << i;

  vis::FalseColorOptions o;
  o.lo = 10.0f;
  o.hi = 20.0f;
  o.colormap = vis::Colormap::kGrey;
  const std::vector<float> w = {15.0f, 10.0f};
  bytes = vis::encode_false_color_png(2, 1, w, o);
  ASSERT_TRUE(bytes.is_ok());
  back = vis::decode_png(*bytes, "fc.png");
  ASSERT_TRUE(back.is_ok());
  EXPECT_EQ(std::lround(back->pixels[0] * 255.0f), 128);
  EXPECT_EQ(std::lround(back->pixels[3] * 255.0f), 0);
  o.hi = o.lo;
  EXPECT_EQ(vis::encode_false_color_png(2, 1, w, o).status().error(), Error::kInvalidArgument);
}

TEST(PngTest, WriteFileAndLimits) {
  TempDir tmp;
  vis::PngImage img;
  img.width = 2;
  img.height = 2;
  img.pixels = {0.0f, 0.25f, 0.5f, 1.0f};
  ASSERT_TRUE(vis::write_png(tmp.file("a.png"), img).is_ok());
  auto back = vis::read_png(tmp.file("a.png"));
  ASSERT_TRUE(back.is_ok());
  EXPECT_EQ(std::lround(back->pixels[1] * 255.0f), 64);
  vis::PngReadOptions o;
  o.max_pixels = 3;
  EXPECT_EQ(vis::read_png(tmp.file("a.png"), o).status().error(), Error::kResourceLimit);
  img.pixels.pop_back();
  EXPECT_EQ(vis::write_png(tmp.file("b.png"), img).error(), Error::kInvalidArgument);
  EXPECT_FALSE(fs::exists(tmp.file("b.png")));
}

// ---------------------------------------------------------------- npy

template <class T>
std::vector<T> random_values(size_t n, std::mt19937_64& rng) {
  std::vector<T> v(n);
  for (T& x : v) {
    if constexpr (std::is_same_v<T, float>) x = std::bit_cast<float>(uint32_t(rng()));
    else if constexpr (std::is_same_v<T, double>) x = std::bit_cast<double>(rng());
    else x = T(rng());
  }
  return v;
}

template <class T>
void npy_round_trip(const char* descr) {
  SCOPED_TRACE(descr);
  std::mt19937_64 rng(42);
  for (int dims = 0; dims <= 4; ++dims) {
    for (int rep = 0; rep < 3; ++rep) {
      std::vector<uint64_t> shape;
      uint64_t n = 1;
      for (int d = 0; d < dims; ++d) {
        shape.push_back(rep == 2 && d == 0 ? 0 : 1 + rng() % 4);
        n *= shape.back();
      }
      std::vector<T> v = random_values<T>(size_t(n), rng);
      auto bytes = vis::encode_npy<T>(shape, v);
      ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
      // NEP 1 framing: magic, version 1.0, data aligned to 64, header ends in '\n'.
      ASSERT_EQ(bytes->compare(0, 8, std::string("\x93NUMPY\x01\x00", 8)), 0);
      const size_t hlen = uint8_t((*bytes)[8]) | size_t(uint8_t((*bytes)[9])) << 8;
      EXPECT_EQ((10 + hlen) % 64, 0u);
      EXPECT_EQ((*bytes)[10 + hlen - 1], '\n');
      EXPECT_NE(bytes->find(std::string("'descr': '") + descr + "'"), std::string::npos);
      EXPECT_EQ(bytes->size(), 10 + hlen + n * sizeof(T));
      auto back = vis::decode_npy(*bytes, "mem.npy");
      ASSERT_TRUE(back.is_ok()) << back.status().to_string();
      EXPECT_EQ(back->shape, shape);
      ASSERT_NE(back->template get<T>(), nullptr);
      ASSERT_EQ(back->template get<T>()->size(), v.size());
      if (!v.empty()) {
        EXPECT_EQ(std::memcmp(back->template get<T>()->data(), v.data(), v.size() * sizeof(T)), 0);
      }
    }
  }
}

TEST(NpyTest, RoundTripEveryDtypeAndRank) {
  npy_round_trip<uint8_t>("|u1");
  npy_round_trip<uint32_t>("<u4");
  npy_round_trip<uint64_t>("<u8");
  npy_round_trip<float>("<f4");
  npy_round_trip<double>("<f8");
}

TEST(NpyTest, HeaderTextMatchesNumpy) {
  // The dict repr numpy writes (numpy.lib.format._write_array_header).
  const std::pair<std::vector<uint64_t>, std::string> cases[] = {
      {{}, "{'descr': '<u4', 'fortran_order': False, 'shape': (), }"},
      {{5}, "{'descr': '<u4', 'fortran_order': False, 'shape': (5,), }"},
      {{3, 4}, "{'descr': '<u4', 'fortran_order': False, 'shape': (3, 4), }"},
  };
  for (const auto& [shape, dict] : cases) {
    uint64_t n = 1;
    for (uint64_t d : shape) n *= d;
    std::vector<uint32_t> v(static_cast<size_t>(n), 7);
    auto bytes = vis::encode_npy<uint32_t>(shape, v);
    ASSERT_TRUE(bytes.is_ok());
    EXPECT_EQ(bytes->substr(10, dict.size()), dict);
  }
}

TEST(NpyTest, BoolAndFiles) {
  TempDir tmp;
  vis::NpyArray a;
  a.shape = {2, 2};
  a.values = std::vector<uint8_t>{1, 0, 0, 1};
  a.is_bool = true;
  ASSERT_TRUE(vis::write_npy(tmp.file("b.npy"), a).is_ok());
  EXPECT_NE(testing_files::read_bytes(tmp.file("b.npy")).find("'|b1'"), std::string::npos);
  auto back = vis::read_npy(tmp.file("b.npy"));
  ASSERT_TRUE(back.is_ok());
  EXPECT_TRUE(back->is_bool);
  EXPECT_EQ(*back->get<uint8_t>(), (std::vector<uint8_t>{1, 0, 0, 1}));
  a.values = std::vector<uint8_t>{1, 0, 2, 1};
  EXPECT_EQ(vis::write_npy(tmp.file("c.npy"), a).error(), Error::kInvalidArgument);
  EXPECT_FALSE(fs::exists(tmp.file("c.npy")));
  const std::vector<uint64_t> shape = {3};
  const std::vector<double> d = {1.0, -2.0, 0.5};
  EXPECT_EQ(vis::write_npy<double>(tmp.file("d.npy"), shape, std::vector<double>{1.0}).error(),
            Error::kInvalidArgument);
  ASSERT_TRUE(vis::write_npy<double>(tmp.file("d.npy"), shape, d).is_ok());
  EXPECT_EQ(*vis::read_npy(tmp.file("d.npy"))->get<double>(), d);
}

TEST(NpyTest, ReadsFilesWrittenByNumpy) {
  auto u1 = vis::read_npy(testing_paths::data("images/ref_u1_2x3.npy"));
  ASSERT_TRUE(u1.is_ok()) << u1.status().to_string();
  EXPECT_EQ(u1->shape, (std::vector<uint64_t>{2, 3}));
  EXPECT_EQ(*u1->get<uint8_t>(), (std::vector<uint8_t>{0, 40, 80, 120, 160, 200}));
  EXPECT_FALSE(u1->is_bool);

  auto be = vis::read_npy(testing_paths::data("images/ref_f4_be.npy"));  // '>f4'
  ASSERT_TRUE(be.is_ok()) << be.status().to_string();
  EXPECT_EQ(be->shape, (std::vector<uint64_t>{4}));
  EXPECT_EQ(*be->get<float>(), (std::vector<float>{1.5f, -2.25f, 0.1f, 3.4028235e38f}));

  auto b1 = vis::read_npy(testing_paths::data("images/ref_b1.npy"));
  ASSERT_TRUE(b1.is_ok()) << b1.status().to_string();
  EXPECT_TRUE(b1->is_bool);
  EXPECT_EQ(*b1->get<uint8_t>(), (std::vector<uint8_t>{1, 0, 0, 1}));

  auto u4 = vis::read_npy(testing_paths::data("images/ref_u4_4d.npy"));
  ASSERT_TRUE(u4.is_ok()) << u4.status().to_string();
  EXPECT_EQ(u4->shape, (std::vector<uint64_t>{2, 1, 3, 2}));
  ASSERT_NE(u4->get<uint32_t>(), nullptr);
  for (uint64_t i = 0; i < 12; ++i) EXPECT_EQ((*u4->get<uint32_t>())[i], uint32_t(i * 400000009 + 7)) << i;

  auto u8 = vis::read_npy(testing_paths::data("images/ref_u8_v2.npy"));  // format 2.0
  ASSERT_TRUE(u8.is_ok()) << u8.status().to_string();
  EXPECT_EQ(u8->shape, (std::vector<uint64_t>{3, 2}));
  EXPECT_EQ(*u8->get<uint64_t>(), (std::vector<uint64_t>{0, 1, 1ull << 63, ~0ull, 12345678901234567890ull, 42}));

  auto f8 = vis::read_npy(testing_paths::data("images/ref_f8_v3_0d.npy"));  // format 3.0, 0-d
  ASSERT_TRUE(f8.is_ok()) << f8.status().to_string();
  EXPECT_TRUE(f8->shape.empty());
  EXPECT_EQ(*f8->get<double>(), (std::vector<double>{3.141592653589793}));
}

std::string npy_with_header(const std::string& dict, const std::string& data) {
  std::string h = dict;
  while ((10 + h.size() + 1) % 64) h += ' ';
  h += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += char(h.size() & 0xff);
  out += char(h.size() >> 8);
  return out + h + data;
}

TEST(NpyTest, HeaderParserIsStrictButAcceptsPythonSpellings) {
  const std::string four(4, '\0');
  // Accepted: other key order, double quotes, no trailing comma, '=' byte order.
  for (const char* dict : {"{'shape': (1,), 'fortran_order': False, 'descr': '<u4'}",
                           "{\"descr\": \"<u4\", \"fortran_order\": False, \"shape\": (1 , ) }",
                           "{'descr':'=u4','fortran_order':False,'shape':(1,),}"}) {
    auto r = vis::decode_npy(npy_with_header(dict, four), "ok.npy");
    EXPECT_TRUE(r.is_ok()) << dict << ": " << r.status().to_string();
  }
  // Refused: (1) is not a tuple, unknown / repeated keys, a bad value, trailing garbage.
  for (const char* dict : {"{'descr': '<u4', 'fortran_order': False, 'shape': (1), }",
                           "{'descr': '<u4', 'fortran_order': False, 'shape': (1,), 'x': 1}",
                           "{'descr': '<u4', 'descr': '<u4', 'fortran_order': False, 'shape': (1,)}",
                           "{'descr': '<u4', 'fortran_order': 0, 'shape': (1,)}",
                           "{'descr': '<u4', 'fortran_order': False, 'shape': (1,)} x",
                           "{'descr': '<i4', 'fortran_order': False, 'shape': (1,)}",
                           "{'descr': '|u4', 'fortran_order': False, 'shape': (1,)}"}) {
    auto r = vis::decode_npy(npy_with_header(dict, four), "bad.npy");
    EXPECT_EQ(r.status().error(), Error::kBadInput) << dict;
    ASSERT_TRUE(r.status().loc().has_value());
    EXPECT_GE(r.status().loc()->byte, 10) << dict;
  }
  // One data byte too many is a size mismatch naming both sizes.
  auto r = vis::decode_npy(npy_with_header("{'descr': '<u4', 'fortran_order': False, 'shape': (1,)}", four + "x"),
                           "long.npy");
  EXPECT_EQ(r.status().error(), Error::kBadInput);
  EXPECT_NE(r.status().message().find("needs 4 bytes"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("has 5 bytes"), std::string::npos) << r.status().message();
}

// ---------------------------------------------------------------- binvox

const std::string kBinvoxHeader2 = "#binvox 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n";

TEST(BinvoxTest, HandComputedTwoCubed) {
  // binvox index = x*4 + z*2 + y with (x, y, z) = (i, j, k).
  // Set (0,0,0) -> 0, (0,1,0) -> 1, (1,1,1) -> 7: runs (1,2) (0,5) (1,1).
  vis::VoxelGrid g;
  g.dims = {2, 2, 2};
  g.voxels.assign(8, 0);
  auto at = [&](int i, int j, int k) -> uint8_t& { return g.voxels[size_t((i * 2 + j) * 2 + k)]; };
  at(0, 0, 0) = at(0, 1, 0) = at(1, 1, 1) = 1;
  const std::string want = kBinvoxHeader2 + std::string("\x01\x02\x00\x05\x01\x01", 6);
  auto bytes = vis::encode_binvox(g);
  ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
  EXPECT_EQ(*bytes, want);
  auto back = vis::decode_binvox(want, "hand.binvox");
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  EXPECT_EQ(back->dims, (std::array<int, 3>{2, 2, 2}));
  EXPECT_EQ(back->voxels, g.voxels);

  // Only (0,0,1): k is the middle binvox axis -> index 2: runs (0,2) (1,1) (0,5).
  g.voxels.assign(8, 0);
  at(0, 0, 1) = 1;
  bytes = vis::encode_binvox(g);
  ASSERT_TRUE(bytes.is_ok());
  EXPECT_EQ(*bytes, kBinvoxHeader2 + std::string("\x00\x02\x01\x01\x00\x05", 6));
  // Only (1,0,0): i is the slowest axis -> index 4: runs (0,4) (1,1) (0,3).
  g.voxels.assign(8, 0);
  at(1, 0, 0) = 1;
  bytes = vis::encode_binvox(g);
  ASSERT_TRUE(bytes.is_ok());
  EXPECT_EQ(*bytes, kBinvoxHeader2 + std::string("\x00\x04\x01\x01\x00\x03", 6));
}

TEST(BinvoxTest, LongRunsSplitAt255) {
  vis::VoxelGrid g;
  g.dims = {8, 8, 8};
  g.voxels.assign(512, 1);
  auto bytes = vis::encode_binvox(g);
  ASSERT_TRUE(bytes.is_ok());
  const std::string runs = bytes->substr(bytes->find("data\n") + 5);
  EXPECT_EQ(runs, std::string("\x01\xff\x01\xff\x01\x02", 6));
  auto back = vis::decode_binvox(*bytes, "full.binvox");
  ASSERT_TRUE(back.is_ok());
  EXPECT_EQ(back->voxels, g.voxels);
}

TEST(BinvoxTest, NonCubicGridIsPaddedAndCroppedBack) {
  TempDir tmp;
  std::mt19937_64 rng(8);
  vis::VoxelGrid g;
  g.dims = {3, 5, 2};
  for (int n = 0; n < 30; ++n) g.voxels.push_back(uint8_t(rng() % 2));
  g.voxels[1] = 1;
  g.translate = {-0.1, 1e-3, 12.5};
  g.scale = 0.3;
  const std::string path = tmp.file("g.binvox");
  ASSERT_TRUE(vis::write_binvox(path, g).is_ok());
  EXPECT_EQ(testing_files::read_bytes(path).substr(0, 21), "#binvox 1\ndim 5 5 5\nt");
  auto cube = vis::read_binvox(path);
  ASSERT_TRUE(cube.is_ok()) << cube.status().to_string();
  EXPECT_EQ(cube->dims, (std::array<int, 3>{5, 5, 5}));
  EXPECT_EQ(cube->translate, g.translate);
  EXPECT_EQ(cube->scale, g.scale);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) {
        const uint8_t want = (i < 3 && j < 5 && k < 2) ? g.voxels[size_t((i * 5 + j) * 2 + k)] : 0;
        ASSERT_EQ(cube->voxels[size_t((i * 5 + j) * 5 + k)], want) << i << j << k;
      }
  vis::BinvoxReadOptions o;
  o.crop_to = {3, 5, 2};
  auto back = vis::read_binvox(path, o);
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  EXPECT_EQ(back->dims, g.dims);
  EXPECT_EQ(back->voxels, g.voxels);
  // A set voxel outside the crop is reported: voxel (0, 0, 1) is set.
  ASSERT_EQ(g.voxels[1], 1);
  o.crop_to = {3, 5, 1};
  auto outside = vis::read_binvox(path, o);
  EXPECT_EQ(outside.status().error(), Error::kBadInput);
  EXPECT_NE(outside.status().message().find("(0, 0, 1)"), std::string::npos) << outside.status().to_string();
}

TEST(BinvoxTest, HeaderVariantsAndRefusals) {
  const std::string runs("\x00\x08", 2);
  auto ok = vis::decode_binvox("#binvox 1\r\n# made by hand\r\ndim 2 2 2\r\ndata\r\n" + runs, "crlf.binvox");
  ASSERT_TRUE(ok.is_ok()) << ok.status().to_string();
  EXPECT_EQ(ok->scale, 1.0);
  EXPECT_EQ(vis::decode_binvox("#binvox 1\ndim 2 2 3\ndata\n" + runs, "nc.binvox").status().error(),
            Error::kUnsupported);
  EXPECT_EQ(vis::decode_binvox("#binvox 1\ndim 2 2 2\nfoo 1\ndata\n" + runs, "kw.binvox").status().loc()->line, 3);
  EXPECT_EQ(vis::decode_binvox(kBinvoxHeader2 + runs + "x", "tail.binvox").status().error(), Error::kBadInput);
  EXPECT_EQ(vis::decode_binvox(kBinvoxHeader2 + std::string("\x00\x00\x00\x08", 4), "zero.binvox").status().error(),
            Error::kBadInput);
  vis::BinvoxReadOptions o;
  o.max_voxels = 7;
  EXPECT_EQ(vis::decode_binvox(kBinvoxHeader2 + runs, "lim.binvox", o).status().error(), Error::kResourceLimit);
  vis::VoxelGrid g;
  g.dims = {2, 2, 2};
  g.voxels.assign(8, 2);
  EXPECT_EQ(vis::encode_binvox(g).status().error(), Error::kInvalidArgument);
}

// ---------------------------------------------------------------- mutated files

// Decoding corrupted bytes must end in a Status, never a crash or kInternal.
// Seeded per iteration, so a failure replays. The ZIP seed and its first
// 3000 mutations include the input that made OpenEXR read past the file
// buffer when the stream was memory-mapped (see MemIStream).
TEST(MutatedInputTest, DecodersReturnStatusNeverCrash) {
  std::vector<std::pair<std::string, std::string>> seeds;  // (extension, bytes)
  {
    std::mt19937_64 rng(1);
    vis::Image img;
    img.width = 19;
    img.height = 40;
    img.channels.reserve(3);
    for (auto& v : img.add_channel("S0", vis::PixelType::kUint).u) v = uint32_t(rng() & 0xff0f);
    for (auto& v : img.add_channel("H", vis::PixelType::kHalf).f) v = float(rng() % 100) / 7.0f;
    for (auto& v : img.add_channel("F", vis::PixelType::kFloat).f) v = float(rng() % 1000) / 3.0f;
    seeds.emplace_back("exr", *vis::encode_exr(img, {ExrCompression::kZip}));
    seeds.emplace_back("exr", *vis::encode_exr(img, {ExrCompression::kPiz}));
  }
  for (const char* f : {"ref_3x2_none.exr", "ref_tiled_5x3.exr", "ref_palette2_4x1.png", "ref_grey16_3x2.png",
                        "ref_u8_v2.npy", "ref_f4_be.npy"}) {
    const std::string path = testing_paths::data(std::string("images/") + f);
    seeds.emplace_back(geom::lower_extension(path), testing_files::read_bytes(path));
  }
  {
    vis::VoxelGrid g;
    g.dims = {6, 4, 5};
    std::mt19937_64 rng(2);
    for (int i = 0; i < 120; ++i) g.voxels.push_back(uint8_t(rng() % 5 == 0));
    seeds.emplace_back("binvox", *vis::encode_binvox(g));
  }
  for (const auto& [ext, orig] : seeds) {
    ASSERT_FALSE(orig.empty());
    for (int i = 0; i < 3000; ++i) {
      std::mt19937_64 rng(static_cast<uint64_t>(i));
      std::string b = orig;
      if (rng() % 3 == 0) b.resize(rng() % b.size());
      const int flips = 1 + int(rng() % 4);
      for (int f = 0; f < flips && !b.empty(); ++f) {
        const size_t at = rng() % b.size();
        if (rng() % 2) b[at] = char(b[at] ^ char(1u << (rng() % 8)));
        else b[at] = char(rng());
      }
      geom::Status s = ext == "npy"   ? vis::decode_npy(b, "m.npy").status()
                       : ext == "exr" ? vis::decode_exr(b, "m.exr").status()
                       : ext == "png" ? vis::decode_png(b, "m.png").status()
                                      : vis::decode_binvox(b, "m.binvox").status();
      const Error e = s.error();
      ASSERT_TRUE(e == Error::kOk || e == Error::kBadInput || e == Error::kUnsupported || e == Error::kResourceLimit)
          << ext << " mutation " << i << ": " << s.to_string();
      if (e != Error::kOk) {
        ASSERT_TRUE(s.loc().has_value()) << ext << " mutation " << i;
        ASSERT_EQ(s.loc()->path, "m." + ext);
      }
    }
  }
}

// ---------------------------------------------------------------- malformed files

struct BadCase {
  const char* file;
  const char* expect;  // a fragment of the message: the check that fired
};

class BadFileTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadFileTest, IsBadInputNamingTheFile) {
  const BadCase& c = GetParam();
  const std::string path = testing_paths::data(std::string("bad/") + c.file);
  ASSERT_TRUE(fs::exists(path)) << path;
  const std::string ext = geom::lower_extension(path);
  geom::Status s;
  if (ext == "npy") s = vis::read_npy(path).status();
  else if (ext == "exr") s = vis::read_exr(path).status();
  else if (ext == "png") s = vis::read_png(path).status();
  else s = vis::read_binvox(path).status();
  EXPECT_EQ(s.error(), Error::kBadInput) << s.to_string();
  ASSERT_TRUE(s.loc().has_value());
  EXPECT_EQ(s.loc()->path, path);
  EXPECT_NE(s.to_string().find(c.file), std::string::npos) << s.to_string();
  EXPECT_NE(s.message().find(c.expect), std::string::npos) << s.to_string();
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadFileTest,
    ::testing::Values(BadCase{"bad_npy_magic.npy", "bad magic"}, BadCase{"bad_npy_truncated.npy", "needs 16 bytes"},
                      BadCase{"bad_npy_huge_shape.npy", "needs 8000000000000000 bytes"},
                      BadCase{"bad_npy_fortran.npy", "fortran order not supported"},
                      BadCase{"bad_npy_dtype.npy", "unsupported dtype '<c8'"},
                      BadCase{"bad_npy_header.npy", "no 'shape' key"}, BadCase{"bad_exr_magic.exr", "bad magic"},
                      BadCase{"bad_exr_truncated.exr", "OpenEXR"}, BadCase{"bad_exr_huge.exr", "100000x100000 image"},
                      BadCase{"bad_exr_attr_size.exr", "claims 2147483647 bytes"},
                      BadCase{"bad_exr_zip_claim.exr", "more pixel data than its compression method can decode"},
                      BadCase{"bad_png_huge.png", "100000x100000 pixels, more than the"},
                      BadCase{"bad_png_signature.png", "bad signature"}, BadCase{"bad_png_truncated.png", "libpng"},
                      BadCase{"bad_png_crc.png", "CRC"}, BadCase{"bad_binvox_magic.binvox", "not a binvox file"},
                      BadCase{"bad_binvox_overflow.binvox", "overflows the grid"},
                      BadCase{"bad_binvox_truncated.binvox", "truncated"},
                      BadCase{"bad_binvox_value.binvox", "neither 0 nor 1"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return testing_names::identifier(info.param.file); });

}  // namespace
