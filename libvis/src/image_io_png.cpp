// PNG previews with libpng: 8-bit writing from floats (grey, RGB(A), false
// colour through viridis) and reading of every PNG colour type to floats.
#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <new>

#include "geom/file_util.h"
#include "vis/image_io.h"

namespace vis {

using geom::Error;
using geom::FileLoc;
using geom::Result;
using geom::Status;

namespace {

// libpng reports errors by longjmp-ing back to the setjmp in the function
// that drives it. The callbacks and those functions hold only trivially
// destructible locals, so no destructor is skipped by the jump.
struct PngIo {
  const std::string_view* in = nullptr;  // reading
  size_t pos = 0;
  std::string* out = nullptr;  // writing
  char message[256] = {0};
};

void on_png_error(png_structp png, png_const_charp msg) {
  PngIo* io = static_cast<PngIo*>(png_get_error_ptr(png));
  std::snprintf(io->message, sizeof io->message, "%s", msg ? msg : "unknown libpng error");
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}  // the library never prints

void on_png_read(png_structp png, png_bytep data, png_size_t len) {
  PngIo* io = static_cast<PngIo*>(png_get_io_ptr(png));
  if (len > io->in->size() - io->pos) png_error(png, "unexpected end of file");
  std::memcpy(data, io->in->data() + io->pos, len);
  io->pos += len;
}

void on_png_write(png_structp png, png_bytep data, png_size_t len) {
  PngIo* io = static_cast<PngIo*>(png_get_io_ptr(png));
  bool failed = false;
  try {
    io->out->append(reinterpret_cast<const char*>(data), len);
  } catch (...) {
    failed = true;
  }
  if (failed) png_error(png, "out of memory");
}

void on_png_flush(png_structp) {}

uint8_t quantize8(float v) {
  if (std::isnan(v)) return 0;
  double c = std::min(1.0, std::max(0.0, double(v)));
  return uint8_t(std::floor(c * 255.0 + 0.5));
}

// Drives libpng over prepared rows; false after a libpng error.
bool png_write_rows(png_structp png, png_infop info, int width, int height, int color_type, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

// Encodes 8-bit samples, `channels` per pixel, rows top to bottom.
Result<std::string> encode_png8(int width, int height, int channels, const std::vector<uint8_t>& samples) {
  static const int kColorType[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                    PNG_COLOR_TYPE_RGB_ALPHA};
  std::string out;
  PngIo io;
  io.out = &out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, on_png_error, on_png_warning);
  if (!png) return Status(Error::kInternal, "libpng: cannot create a write struct");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return Status(Error::kInternal, "libpng: cannot create an info struct");
  }
  png_set_write_fn(png, &io, on_png_write, on_png_flush);
  std::vector<png_bytep> rows(static_cast<size_t>(height));
  const size_t stride = size_t(width) * size_t(channels);
  for (int y = 0; y < height; ++y) rows[size_t(y)] = const_cast<png_bytep>(samples.data() + size_t(y) * stride);
  bool ok = png_write_rows(png, info, width, height, kColorType[channels], rows.data());
  png_destroy_write_struct(&png, &info);
  if (!ok) return Status(Error::kInternal, std::string("libpng failed to encode: ") + io.message);
  return out;
}

Status invalid(const std::string& msg) { return Status(Error::kInvalidArgument, msg); }

Status with_path(const Status& s, const std::string& path) { return Status(s.error(), s.message(), FileLoc{path}); }

// matplotlib's _viridis_data (CC0), each component rounded: round(255 * v).
constexpr std::array<std::array<uint8_t, 3>, 256> kViridis = {{
    {68, 1, 84},    {68, 2, 86},    {69, 4, 87},    {69, 5, 89},    {70, 7, 90},    {70, 8, 92},    {70, 10, 93},
    {70, 11, 94},   {71, 13, 96},   {71, 14, 97},   {71, 16, 99},   {71, 17, 100},  {71, 19, 101},  {72, 20, 103},
    {72, 22, 104},  {72, 23, 105},  {72, 24, 106},  {72, 26, 108},  {72, 27, 109},  {72, 28, 110},  {72, 29, 111},
    {72, 31, 112},  {72, 32, 113},  {72, 33, 115},  {72, 35, 116},  {72, 36, 117},  {72, 37, 118},  {72, 38, 119},
    {72, 40, 120},  {72, 41, 121},  {71, 42, 122},  {71, 44, 122},  {71, 45, 123},  {71, 46, 124},  {71, 47, 125},
    {70, 48, 126},  {70, 50, 126},  {70, 51, 127},  {70, 52, 128},  {69, 53, 129},  {69, 55, 129},  {69, 56, 130},
    {68, 57, 131},  {68, 58, 131},  {68, 59, 132},  {67, 61, 132},  {67, 62, 133},  {66, 63, 133},  {66, 64, 134},
    {66, 65, 134},  {65, 66, 135},  {65, 68, 135},  {64, 69, 136},  {64, 70, 136},  {63, 71, 136},  {63, 72, 137},
    {62, 73, 137},  {62, 74, 137},  {62, 76, 138},  {61, 77, 138},  {61, 78, 138},  {60, 79, 138},  {60, 80, 139},
    {59, 81, 139},  {59, 82, 139},  {58, 83, 139},  {58, 84, 140},  {57, 85, 140},  {57, 86, 140},  {56, 88, 140},
    {56, 89, 140},  {55, 90, 140},  {55, 91, 141},  {54, 92, 141},  {54, 93, 141},  {53, 94, 141},  {53, 95, 141},
    {52, 96, 141},  {52, 97, 141},  {51, 98, 141},  {51, 99, 141},  {50, 100, 142}, {50, 101, 142}, {49, 102, 142},
    {49, 103, 142}, {49, 104, 142}, {48, 105, 142}, {48, 106, 142}, {47, 107, 142}, {47, 108, 142}, {46, 109, 142},
    {46, 110, 142}, {46, 111, 142}, {45, 112, 142}, {45, 113, 142}, {44, 113, 142}, {44, 114, 142}, {44, 115, 142},
    {43, 116, 142}, {43, 117, 142}, {42, 118, 142}, {42, 119, 142}, {42, 120, 142}, {41, 121, 142}, {41, 122, 142},
    {41, 123, 142}, {40, 124, 142}, {40, 125, 142}, {39, 126, 142}, {39, 127, 142}, {39, 128, 142}, {38, 129, 142},
    {38, 130, 142}, {38, 130, 142}, {37, 131, 142}, {37, 132, 142}, {37, 133, 142}, {36, 134, 142}, {36, 135, 142},
    {35, 136, 142}, {35, 137, 142}, {35, 138, 141}, {34, 139, 141}, {34, 140, 141}, {34, 141, 141}, {33, 142, 141},
    {33, 143, 141}, {33, 144, 141}, {33, 145, 140}, {32, 146, 140}, {32, 146, 140}, {32, 147, 140}, {31, 148, 140},
    {31, 149, 139}, {31, 150, 139}, {31, 151, 139}, {31, 152, 139}, {31, 153, 138}, {31, 154, 138}, {30, 155, 138},
    {30, 156, 137}, {30, 157, 137}, {31, 158, 137}, {31, 159, 136}, {31, 160, 136}, {31, 161, 136}, {31, 161, 135},
    {31, 162, 135}, {32, 163, 134}, {32, 164, 134}, {33, 165, 133}, {33, 166, 133}, {34, 167, 133}, {34, 168, 132},
    {35, 169, 131}, {36, 170, 131}, {37, 171, 130}, {37, 172, 130}, {38, 173, 129}, {39, 173, 129}, {40, 174, 128},
    {41, 175, 127}, {42, 176, 127}, {44, 177, 126}, {45, 178, 125}, {46, 179, 124}, {47, 180, 124}, {49, 181, 123},
    {50, 182, 122}, {52, 182, 121}, {53, 183, 121}, {55, 184, 120}, {56, 185, 119}, {58, 186, 118}, {59, 187, 117},
    {61, 188, 116}, {63, 188, 115}, {64, 189, 114}, {66, 190, 113}, {68, 191, 112}, {70, 192, 111}, {72, 193, 110},
    {74, 193, 109}, {76, 194, 108}, {78, 195, 107}, {80, 196, 106}, {82, 197, 105}, {84, 197, 104}, {86, 198, 103},
    {88, 199, 101}, {90, 200, 100}, {92, 200, 99},  {94, 201, 98},  {96, 202, 96},  {99, 203, 95},  {101, 203, 94},
    {103, 204, 92}, {105, 205, 91}, {108, 205, 90}, {110, 206, 88}, {112, 207, 87}, {115, 208, 86}, {117, 208, 84},
    {119, 209, 83}, {122, 209, 81}, {124, 210, 80}, {127, 211, 78}, {129, 211, 77}, {132, 212, 75}, {134, 213, 73},
    {137, 213, 72}, {139, 214, 70}, {142, 214, 69}, {144, 215, 67}, {147, 215, 65}, {149, 216, 64}, {152, 216, 62},
    {155, 217, 60}, {157, 217, 59}, {160, 218, 57}, {162, 218, 55}, {165, 219, 54}, {168, 219, 52}, {170, 220, 50},
    {173, 220, 48}, {176, 221, 47}, {178, 221, 45}, {181, 222, 43}, {184, 222, 41}, {186, 222, 40}, {189, 223, 38},
    {192, 223, 37}, {194, 223, 35}, {197, 224, 33}, {200, 224, 32}, {202, 225, 31}, {205, 225, 29}, {208, 225, 28},
    {210, 226, 27}, {213, 226, 26}, {216, 226, 25}, {218, 227, 25}, {221, 227, 24}, {223, 227, 24}, {226, 228, 24},
    {229, 228, 25}, {231, 228, 25}, {234, 229, 26}, {236, 229, 27}, {239, 229, 28}, {241, 229, 29}, {244, 230, 30},
    {246, 230, 32}, {248, 230, 33}, {251, 231, 35}, {253, 231, 37},
}};

std::array<std::array<uint8_t, 3>, 256> make_grey() {
  std::array<std::array<uint8_t, 3>, 256> t{};
  for (int i = 0; i < 256; ++i) t[size_t(i)] = {uint8_t(i), uint8_t(i), uint8_t(i)};
  return t;
}

}  // namespace

Result<std::string> encode_png(const PngImage& image) {
  if (image.width < 1 || image.height < 1)
    return invalid("PNG image size " + std::to_string(image.width) + "x" + std::to_string(image.height) + " is empty");
  if (image.channels < 1 || image.channels > 4)
    return invalid("PNG images have 1 to 4 channels, not " + std::to_string(image.channels));
  if (uint64_t(image.width) > 0x7fffffffu || uint64_t(image.height) > 0x7fffffffu)
    return invalid("PNG image too large");
  const size_t n = size_t(image.width) * size_t(image.height) * size_t(image.channels);
  if (image.pixels.size() != n)
    return invalid("PNG image holds " + std::to_string(image.pixels.size()) + " samples, expected " +
                   std::to_string(n));
  std::vector<uint8_t> samples(n);
  for (size_t i = 0; i < n; ++i) samples[i] = quantize8(image.pixels[i]);
  return encode_png8(image.width, image.height, image.channels, samples);
}

Status write_png(const std::string& path, const PngImage& image) {
  Result<std::string> bytes = encode_png(image);
  if (!bytes) return with_path(bytes.status(), path);
  return geom::write_file_atomic(path, *bytes);
}

const std::array<std::array<uint8_t, 3>, 256>& colormap_table(Colormap map) {
  static const std::array<std::array<uint8_t, 3>, 256> grey = make_grey();
  return map == Colormap::kGrey ? grey : kViridis;
}

Result<std::string> encode_false_color_png(int width, int height, std::span<const float> values,
                                           const FalseColorOptions& options) {
  if (width < 1 || height < 1)
    return invalid("PNG image size " + std::to_string(width) + "x" + std::to_string(height) + " is empty");
  const size_t n = size_t(width) * size_t(height);
  if (values.size() != n)
    return invalid("false-colour image holds " + std::to_string(values.size()) + " values, expected " +
                   std::to_string(n));
  if (!std::isfinite(options.lo) || !std::isfinite(options.hi) || options.lo == options.hi)
    return invalid("false-colour range [lo, hi] must be finite with lo != hi");
  const auto& table = colormap_table(options.colormap);
  const double lo = options.lo, span = double(options.hi) - double(options.lo);
  std::vector<uint8_t> rgb(n * 3);
  for (size_t i = 0; i < n; ++i) {
    const float v = values[i];
    std::array<uint8_t, 3> c = options.nan_color;
    if (!std::isnan(v)) {
      double t = std::min(1.0, std::max(0.0, (double(v) - lo) / span));
      c = table[size_t(std::min(255.0, std::floor(t * 256.0)))];
    }
    std::memcpy(&rgb[i * 3], c.data(), 3);
  }
  return encode_png8(width, height, 3, rgb);
}

Status write_false_color_png(const std::string& path, int width, int height, std::span<const float> values,
                             const FalseColorOptions& options) {
  Result<std::string> bytes = encode_false_color_png(width, height, values, options);
  if (!bytes) return with_path(bytes.status(), path);
  return geom::write_file_atomic(path, *bytes);
}

namespace {

enum class PngReadOutcome { kOk, kLibpngError, kTooLarge, kImplausible, kOutOfMemory };

struct PngHeaderInfo {
  png_uint_32 width = 0, height = 0;
  int channels = 0, bit_depth = 0;
};

// Drives libpng over the whole file; rows are allocated only after the IHDR
// size was compared with `max_pixels`.
PngReadOutcome png_read_all(png_structp png, png_infop info, uint64_t max_pixels, size_t file_size, PngHeaderInfo& hi,
                            std::vector<uint8_t>& buf, std::vector<png_bytep>& rows) {
  if (setjmp(png_jmpbuf(png))) return PngReadOutcome::kLibpngError;
  png_set_user_limits(png, 0x7fffffffu, 0x7fffffffu);
  png_read_info(png, info);
  hi.width = png_get_image_width(png, info);
  hi.height = png_get_image_height(png, info);
  const int color_type = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color_type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  hi.channels = png_get_channels(png, info);
  hi.bit_depth = png_get_bit_depth(png, info);
  const size_t rowbytes = png_get_rowbytes(png, info);
  // IDAT is a zlib stream inside the file, and deflate inflates at most
  // 1032:1: a larger claim is a corrupt header, not an allocation.
  uint64_t claimed = 0;
  if (__builtin_mul_overflow(uint64_t(rowbytes), uint64_t(hi.height), &claimed) ||
      claimed > uint64_t(file_size) * 1100 + 65536)
    return PngReadOutcome::kImplausible;
  if (uint64_t(hi.width) > max_pixels / uint64_t(hi.height)) return PngReadOutcome::kTooLarge;
  try {
    buf.resize(rowbytes * size_t(hi.height));
    rows.resize(size_t(hi.height));
  } catch (const std::bad_alloc&) {
    return PngReadOutcome::kOutOfMemory;
  }
  for (size_t y = 0; y < size_t(hi.height); ++y) rows[y] = buf.data() + y * rowbytes;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  return PngReadOutcome::kOk;
}

}  // namespace

Result<PngImage> decode_png(std::string_view bytes, const std::string& name, const PngReadOptions& options) {
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0)
    return geom::bad_input("not a PNG file (bad signature)", FileLoc{name, 0, 0});
  PngIo io;
  io.in = &bytes;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &io, on_png_error, on_png_warning);
  if (!png) return Status(Error::kInternal, "libpng: cannot create a read struct", FileLoc{name});
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return Status(Error::kInternal, "libpng: cannot create an info struct", FileLoc{name});
  }
  png_set_read_fn(png, &io, on_png_read);
  PngHeaderInfo hi;
  std::vector<uint8_t> buf;
  std::vector<png_bytep> rows;
  PngReadOutcome outcome = png_read_all(png, info, options.max_pixels, bytes.size(), hi, buf, rows);
  png_destroy_read_struct(&png, &info, nullptr);
  switch (outcome) {
    case PngReadOutcome::kLibpngError:
      return geom::bad_input(std::string("libpng: ") + io.message + " (decoding stopped at this byte)",
                             FileLoc{name, 0, int64_t(io.pos)});
    case PngReadOutcome::kTooLarge:
      return Status(Error::kResourceLimit,
                    "PNG image of " + std::to_string(hi.width) + "x" + std::to_string(hi.height) +
                        " pixels exceeds the limit of " + std::to_string(options.max_pixels) + " pixels",
                    FileLoc{name});
    case PngReadOutcome::kImplausible:
      return geom::bad_input("header claims " + std::to_string(hi.width) + "x" + std::to_string(hi.height) +
                                 " pixels, more than the " + std::to_string(bytes.size()) +
                                 " bytes of this file can decode to",
                             FileLoc{name, 0, 16});
    case PngReadOutcome::kOutOfMemory:
      return Status(Error::kResourceLimit, "out of memory while decoding the PNG image", FileLoc{name});
    case PngReadOutcome::kOk: break;
  }
  PngImage img;
  img.width = int(hi.width);
  img.height = int(hi.height);
  img.channels = hi.channels;
  const size_t n = size_t(hi.width) * size_t(hi.height) * size_t(hi.channels);
  img.pixels.resize(n);
  const size_t per_row = size_t(hi.width) * size_t(hi.channels);
  for (size_t y = 0; y < size_t(hi.height); ++y) {
    const uint8_t* r = rows[y];
    float* dst = img.pixels.data() + y * per_row;
    if (hi.bit_depth == 16) {  // PNG samples are big-endian
      for (size_t i = 0; i < per_row; ++i) dst[i] = float((unsigned(r[2 * i]) << 8 | r[2 * i + 1]) / 65535.0);
    } else {
      for (size_t i = 0; i < per_row; ++i) dst[i] = float(r[i] / 255.0);
    }
  }
  return img;
}

Result<PngImage> read_png(const std::string& path, const PngReadOptions& options) {
  return geom::decode_file(path, geom::kMaxFileBytes, decode_png, options);
}

}  // namespace vis
