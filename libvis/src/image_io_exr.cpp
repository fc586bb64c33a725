// OpenEXR reading and writing through in-memory streams, and the slicemap /
// bitmask packing into 32-bit UINT channels (SPEC.md "Voxel grids").
#include <Iex.h>
#include <ImathBox.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfThreading.h>
#include <half.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>
#include <limits>
#include <map>
#include <new>

#include "geom/file_util.h"
#include "vis/image_io.h"

namespace vis {

using geom::Error;
using geom::FileLoc;
using geom::Result;
using geom::Status;

const ImageChannel* Image::find(std::string_view name) const {
  for (const ImageChannel& c : channels)
    if (c.name == name) return &c;
  return nullptr;
}

ImageChannel* Image::find(std::string_view name) {
  for (ImageChannel& c : channels)
    if (c.name == name) return &c;
  return nullptr;
}

ImageChannel& Image::add_channel(std::string name, PixelType type) {
  VISCELL_CHECK_GT(width, 0);
  VISCELL_CHECK_GT(height, 0);
  ImageChannel& c = channels.emplace_back();
  c.name = std::move(name);
  c.type = type;
  size_t n = size_t(width) * size_t(height);
  if (type == PixelType::kUint) c.u.assign(n, 0u);
  else c.f.assign(n, 0.0f);
  return c;
}

namespace detail {
namespace {

// Reads from a byte string that outlives the stream. Short reads throw, as
// OpenEXR expects; the exception is converted to a Status by the caller.
// Deliberately not memory-mapped: with a mapped stream OpenEXR 3.1 decodes a
// chunk that claims fewer bytes than its lines need straight from the file
// buffer and reads past its end (found by mutating files under ASan); copied
// into OpenEXR's own line buffers, such a chunk stays in bounds.
class MemIStream final : public Imf::IStream {
 public:
  MemIStream(std::string_view bytes, const std::string& name)
      : Imf::IStream(name.c_str()), data_(bytes.data()), size_(bytes.size()) {}
  bool isMemoryMapped() const override { return false; }
  bool read(char c[], int n) override {
    if (n < 0 || uint64_t(n) > size_ || pos_ > size_ - uint64_t(n))
      throw Iex::InputExc("unexpected end of file (reading " + std::to_string(n) + " bytes at byte " +
                          std::to_string(pos_) + ")");
    std::memcpy(c, data_ + pos_, size_t(n));
    pos_ += uint64_t(n);
    return pos_ < size_;
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = pos; }

 private:
  const char* data_;
  uint64_t size_;
  uint64_t pos_ = 0;
};

// Appends to (and, after a seek back, overwrites within) a byte string.
class MemOStream final : public Imf::OStream {
 public:
  MemOStream() : Imf::OStream("<memory>") {}
  void write(const char c[], int n) override {
    if (n <= 0) return;
    uint64_t end = pos_ + uint64_t(n);
    if (end > buf_.size()) buf_.resize(size_t(end), '\0');
    std::memcpy(buf_.data() + pos_, c, size_t(n));
    pos_ = end;
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }
  std::string& bytes() { return buf_; }

 private:
  std::string buf_;
  uint64_t pos_ = 0;
};

int32_t le_i32(std::string_view b, size_t at) {
  uint32_t v = uint32_t(uint8_t(b[at])) | uint32_t(uint8_t(b[at + 1])) << 8 | uint32_t(uint8_t(b[at + 2])) << 16 |
               uint32_t(uint8_t(b[at + 3])) << 24;
  return int32_t(v);
}

// What the header walk learns before OpenEXR is given the data.
struct ExrHeaderFacts {
  int64_t x_min = 0, y_min = 0, x_max = -1, y_max = -1;
  int compression = -1;
  int channel_count = 0;
  uint64_t bytes_per_pixel = 0;  // as stored: HALF 2, UINT and FLOAT 4
  bool tiled = false;
  uint32_t tile_w = 0, tile_h = 0;
  size_t header_end = 0;  // first byte of the chunk offset table
};

// Scanlines per chunk of each compression method (OpenEXR file layout).
int lines_per_chunk(int compression) {
  switch (compression) {
    case 0:
    case 1:
    case 2: return 1;  // NONE, RLE, ZIPS
    case 3:
    case 5: return 16;  // ZIP, PXR24
    case 4:
    case 6:
    case 7:
    case 8: return 32;   // PIZ, B44, B44A, DWAA
    case 9: return 256;  // DWAB
    default: return 0;
  }
}

// An upper bound on (decoded bytes) / (compressed bytes) of each method, so
// that a small file cannot make us allocate for a huge claimed image: RLE
// turns 2 bytes into at most 128; deflate (ZIP, ZIPS) inflates at most 1032:1,
// PXR24 adds its 4:3 float packing before deflate; PIZ's Huffman spends at
// least 10 bits on a run of 256 16-bit values; B44(A) packs a 4x4 HALF block
// into no less than 3 bytes; DWA (lossy DCT, zlib on top) gets a loose bound.
uint64_t max_compression_ratio(int compression) {
  switch (compression) {
    case 0: return 1;
    case 1: return 128;
    case 2:
    case 3: return 1100;
    case 4: return 4096;
    case 5: return 2200;
    case 6:
    case 7: return 16;
    default: return uint64_t(1) << 17;
  }
}

// Walks the single-part header with bounds checks so that sizes claimed by
// the file are compared with the bytes present before anything is allocated.
Status walk_exr_header(std::string_view b, const std::string& name, ExrHeaderFacts& facts) {
  auto bad = [&](const std::string& msg, size_t at) { return geom::bad_input(msg, FileLoc{name, 0, int64_t(at)}); };
  if (b.size() < 8 || le_i32(b, 0) != 20000630) return bad("not an OpenEXR file (bad magic number)", 0);
  int32_t version = le_i32(b, 4);
  if ((version & 0xff) != 2) return bad("unsupported OpenEXR version " + std::to_string(version & 0xff), 4);
  const int32_t kTiled = 0x200, kLongNames = 0x400, kNonImage = 0x800, kMultiPart = 0x1000;
  if (version & ~(0xff | kTiled | kLongNames | kNonImage | kMultiPart))
    return bad("unknown OpenEXR version flags " + std::to_string(version >> 8), 4);
  if (version & kMultiPart)
    return Status(Error::kUnsupported, "multi-part OpenEXR files are not supported", FileLoc{name, 0, 4});
  if (version & kNonImage)
    return Status(Error::kUnsupported, "deep OpenEXR files are not supported", FileLoc{name, 0, 4});
  facts.tiled = (version & kTiled) != 0;

  size_t pos = 8;
  auto read_cstr = [&](std::string& out, size_t max_len) -> bool {
    size_t start = pos;
    while (pos < b.size() && b[pos] != '\0') {
      if (pos - start >= max_len) return false;
      ++pos;
    }
    if (pos >= b.size()) return false;
    out.assign(b, start, pos - start);
    ++pos;
    return true;
  };
  bool have_window = false, have_channels = false, have_compression = false, have_tiles = false;
  for (;;) {
    size_t attr_at = pos;
    std::string attr_name, type_name;
    if (!read_cstr(attr_name, 255)) return bad("truncated or malformed header attribute name", attr_at);
    if (attr_name.empty()) break;  // end of header
    if (!read_cstr(type_name, 255))
      return bad("truncated or malformed type name of attribute '" + attr_name + "'", attr_at);
    if (b.size() - pos < 4) return bad("truncated header: no size for attribute '" + attr_name + "'", pos);
    int32_t size = le_i32(b, pos);
    pos += 4;
    if (size < 0 || uint64_t(size) > b.size() - pos)
      return bad("attribute '" + attr_name + "' claims " + std::to_string(size) + " bytes but only " +
                     std::to_string(b.size() - pos) + " remain",
                 pos - 4);
    size_t value_at = pos, value_end = pos + size_t(size);
    if (attr_name == "dataWindow") {
      if (type_name != "box2i" || size != 16) return bad("attribute 'dataWindow' is not a box2i", attr_at);
      facts.x_min = le_i32(b, value_at);
      facts.y_min = le_i32(b, value_at + 4);
      facts.x_max = le_i32(b, value_at + 8);
      facts.y_max = le_i32(b, value_at + 12);
      have_window = true;
    } else if (attr_name == "compression") {
      if (type_name != "compression" || size != 1) return bad("attribute 'compression' is malformed", attr_at);
      facts.compression = uint8_t(b[value_at]);
      if (lines_per_chunk(facts.compression) == 0)
        return bad("unknown compression method " + std::to_string(facts.compression), value_at);
      have_compression = true;
    } else if (attr_name == "tiles") {
      if (type_name != "tiledesc" || size != 9) return bad("attribute 'tiles' is not a tiledesc", attr_at);
      facts.tile_w = uint32_t(le_i32(b, value_at));
      facts.tile_h = uint32_t(le_i32(b, value_at + 4));
      have_tiles = true;
    } else if (attr_name == "channels") {
      if (type_name != "chlist") return bad("attribute 'channels' is not a chlist", attr_at);
      size_t p = value_at;
      for (;;) {
        size_t ch_at = p;
        size_t start = p;
        while (p < value_end && b[p] != '\0') ++p;
        if (p >= value_end) return bad("truncated channel list", ch_at);
        std::string ch_name(b, start, p - start);
        ++p;
        if (ch_name.empty()) break;
        if (value_end - p < 16) return bad("truncated description of channel '" + ch_name + "'", ch_at);
        int32_t type = le_i32(b, p);
        int32_t xs = le_i32(b, p + 8), ys = le_i32(b, p + 12);
        if (type < 0 || type > 2)
          return bad("channel '" + ch_name + "' has unknown pixel type " + std::to_string(type), p);
        if (xs != 1 || ys != 1)
          return Status(Error::kUnsupported,
                        "channel '" + ch_name + "' is subsampled (" + std::to_string(xs) + "x" + std::to_string(ys) +
                            "); only full-resolution channels are supported",
                        FileLoc{name, 0, int64_t(p + 8)});
        p += 16;
        ++facts.channel_count;
        facts.bytes_per_pixel += type == 1 ? 2 : 4;
      }
      have_channels = true;
    }
    pos = value_end;
  }
  facts.header_end = pos;
  if (!have_window) return bad("header has no 'dataWindow' attribute", 8);
  if (!have_channels) return bad("header has no 'channels' attribute", 8);
  if (!have_compression) return bad("header has no 'compression' attribute", 8);
  if (facts.tiled && !have_tiles) return bad("tiled file without a 'tiles' attribute", 8);
  if (facts.x_max < facts.x_min || facts.y_max < facts.y_min) return bad("empty or inverted data window", 8);
  if (facts.tiled && (facts.tile_w == 0 || facts.tile_h == 0)) return bad("tile size of 0", 8);
  return Status::ok();
}

}  // namespace
}  // namespace detail

namespace {

Imf::Compression to_imf(ExrCompression c) {
  switch (c) {
    case ExrCompression::kNone: return Imf::NO_COMPRESSION;
    case ExrCompression::kZip: return Imf::ZIP_COMPRESSION;
    case ExrCompression::kPiz: return Imf::PIZ_COMPRESSION;
    case ExrCompression::kRle: return Imf::RLE_COMPRESSION;
    case ExrCompression::kZips: return Imf::ZIPS_COMPRESSION;
  }
  return Imf::ZIP_COMPRESSION;
}

Imf::PixelType to_imf(PixelType t) {
  switch (t) {
    case PixelType::kUint: return Imf::UINT;
    case PixelType::kHalf: return Imf::HALF;
    case PixelType::kFloat: return Imf::FLOAT;
  }
  return Imf::FLOAT;
}

Status invalid(const std::string& msg) { return Status(Error::kInvalidArgument, msg); }

}  // namespace

namespace {

// The file of `header` with the pixels of `fb`. Chunks are compressed on the cores --threads allows
// (OpenEXR's own pool); the file is the same for any count.
std::string encode_framebuffer(const Imf::Header& header, const Imf::FrameBuffer& fb, int height) {
  detail::MemOStream os;
  {
    // The destructor writes the chunk offset table: keep it in this scope.
    const int threads = tbb::this_task_arena::max_concurrency();
    if (threads > 1 && Imf::globalThreadCount() < threads) Imf::setGlobalThreadCount(threads);
    Imf::OutputFile out(os, header, threads > 1 ? threads : 0);
    out.setFrameBuffer(fb);
    out.writePixels(height);
  }
  return std::move(os.bytes());
}

}  // namespace

Result<std::string> encode_exr(const Image& image, const ExrWriteOptions& options) {
  if (image.width < 1 || image.height < 1)
    return invalid("EXR image size " + std::to_string(image.width) + "x" + std::to_string(image.height) + " is empty");
  if (image.channels.empty()) return invalid("EXR image has no channel");
  const size_t n = size_t(image.width) * size_t(image.height);
  for (size_t i = 0; i < image.channels.size(); ++i) {
    const ImageChannel& c = image.channels[i];
    if (c.name.empty()) return invalid("EXR channel " + std::to_string(i) + " has an empty name");
    if (c.name.size() > 255) return invalid("EXR channel name longer than 255 bytes");
    for (size_t j = 0; j < i; ++j)
      if (image.channels[j].name == c.name) return invalid("EXR channel name '" + c.name + "' is repeated");
    size_t have = c.type == PixelType::kUint ? c.u.size() : c.f.size();
    if (have != n)
      return invalid("EXR channel '" + c.name + "' holds " + std::to_string(have) + " samples, expected " +
                     std::to_string(n));
  }
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = to_imf(options.compression);
    std::vector<std::vector<half>> halves;  // HALF channels converted once, kept alive for writing
    halves.reserve(image.channels.size());
    Imf::FrameBuffer fb;
    for (const ImageChannel& c : image.channels) {
      header.channels().insert(c.name, Imf::Channel(to_imf(c.type)));
      if (c.type == PixelType::kUint) {
        fb.insert(c.name, Imf::Slice(Imf::UINT, reinterpret_cast<char*>(const_cast<uint32_t*>(c.u.data())),
                                     sizeof(uint32_t), sizeof(uint32_t) * size_t(image.width)));
      } else if (c.type == PixelType::kFloat) {
        fb.insert(c.name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(c.f.data())), sizeof(float),
                                     sizeof(float) * size_t(image.width)));
      } else {
        std::vector<half>& h = halves.emplace_back(n);
        for (size_t i = 0; i < n; ++i) h[i] = half(c.f[i]);
        fb.insert(c.name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(h.data()), sizeof(half),
                                     sizeof(half) * size_t(image.width)));
      }
    }
    return encode_framebuffer(header, fb, image.height);
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "out of memory while encoding an EXR image");
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("OpenEXR failed to encode: ") + e.what());
  }
}

Status write_exr(const std::string& path, const Image& image, const ExrWriteOptions& options) {
  Result<std::string> bytes = encode_exr(image, options);
  if (!bytes) {
    Status s = bytes.status();
    return Status(s.error(), s.message(), FileLoc{path});
  }
  return geom::write_file_atomic(path, *bytes);
}

Result<Image> decode_exr(std::string_view bytes, const std::string& name, const ExrReadOptions& options) {
  detail::ExrHeaderFacts facts;
  VISCELL_RETURN_IF_ERROR(detail::walk_exr_header(bytes, name, facts));

  const uint64_t w = uint64_t(facts.x_max - facts.x_min + 1), h = uint64_t(facts.y_max - facts.y_min + 1);
  // Every chunk costs 8 bytes in the offset table plus its own header (y and
  // size for scanlines; tile x, y, level x, level y and size for tiles).
  uint64_t chunks = 0, chunk_header = 0;
  if (facts.tiled) {
    chunks = ((w + facts.tile_w - 1) / facts.tile_w) * ((h + facts.tile_h - 1) / facts.tile_h);
    chunk_header = 20;
  } else {
    uint64_t lines = uint64_t(detail::lines_per_chunk(facts.compression));
    chunks = (h + lines - 1) / lines;
    chunk_header = 8;
  }
  const uint64_t min_size = uint64_t(facts.header_end) + chunks * (8 + chunk_header);
  if (uint64_t(bytes.size()) < min_size)
    return geom::bad_input("header claims a " + std::to_string(w) + "x" + std::to_string(h) + " image in " +
                               std::to_string(chunks) + " chunks, which needs at least " + std::to_string(min_size) +
                               " bytes, but the file has " + std::to_string(bytes.size()),
                           FileLoc{name, 0, int64_t(facts.header_end)});
  // The claim is compared with what the file's bytes can decode to (an overflow is a huge claim).
  uint64_t claimed = 0, decodable = 0;
  const bool claim_overflows =
      __builtin_mul_overflow(w, h, &claimed) || __builtin_mul_overflow(claimed, facts.bytes_per_pixel, &claimed);
  if (__builtin_mul_overflow(uint64_t(bytes.size()), detail::max_compression_ratio(facts.compression), &decodable))
    decodable = std::numeric_limits<uint64_t>::max() - 4096;
  decodable += 4096;
  if (claim_overflows || claimed > decodable)
    return geom::bad_input("header claims a " + std::to_string(w) + "x" + std::to_string(h) + " image of " +
                               std::to_string(facts.channel_count) + " channels, more pixel data than its " +
                               "compression method can decode from a file of " + std::to_string(bytes.size()) +
                               " bytes",
                           FileLoc{name, 0, int64_t(facts.header_end)});
  if (w > uint64_t(std::numeric_limits<int>::max()) || h > uint64_t(std::numeric_limits<int>::max()))
    return Status(Error::kUnsupported, "EXR data window wider or taller than 2^31-1 pixels", FileLoc{name, 0, 8});
  if (w > options.max_pixels / h)
    return Status(Error::kResourceLimit,
                  "EXR image of " + std::to_string(w) + "x" + std::to_string(h) + " pixels exceeds the limit of " +
                      std::to_string(options.max_pixels) + " pixels",
                  FileLoc{name});
  const uint64_t pixels = w * h;
  if (facts.channel_count > 0 && pixels > options.max_bytes / (4 * uint64_t(facts.channel_count)))
    return Status(Error::kResourceLimit,
                  "decoding " + std::to_string(facts.channel_count) + " channels of " + std::to_string(pixels) +
                      " pixels needs more than the limit of " + std::to_string(options.max_bytes) + " bytes",
                  FileLoc{name});

  try {
    detail::MemIStream is(bytes, name);
    Imf::InputFile in(is);
    const Imath::Box2i dw = in.header().dataWindow();
    if (dw.min.x != facts.x_min || dw.min.y != facts.y_min || dw.max.x != facts.x_max || dw.max.y != facts.y_max)
      return Status(Error::kInternal, "OpenEXR read a different data window than the header walk", FileLoc{name});
    Image img;
    img.width = int(w);
    img.height = int(h);
    Imf::FrameBuffer fb;
    const Imf::ChannelList& list = in.header().channels();
    for (Imf::ChannelList::ConstIterator it = list.begin(); it != list.end(); ++it) {
      const Imf::Channel& ch = it.channel();
      if (ch.xSampling != 1 || ch.ySampling != 1)
        return Status(Error::kUnsupported, std::string("channel '") + it.name() + "' is subsampled", FileLoc{name});
      PixelType t = ch.type == Imf::UINT   ? PixelType::kUint
                    : ch.type == Imf::HALF ? PixelType::kHalf
                                           : PixelType::kFloat;
      ImageChannel& c = img.add_channel(it.name(), t);
      if (t == PixelType::kUint) fb.insert(it.name(), Imf::Slice::Make(Imf::UINT, c.u.data(), dw, sizeof(uint32_t)));
      else  // HALF is converted to float by OpenEXR, exactly
        fb.insert(it.name(), Imf::Slice::Make(Imf::FLOAT, c.f.data(), dw, sizeof(float)));
    }
    // Slices point into the vectors: no channel is added after this point.
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return img;
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "out of memory while decoding the EXR image", FileLoc{name});
  } catch (const std::exception& e) {
    return geom::bad_input(std::string("OpenEXR: ") + e.what(), FileLoc{name});
  }
}

Result<Image> read_exr(const std::string& path, const ExrReadOptions& options) {
  return geom::decode_file(path, geom::kMaxFileBytes, decode_exr, options);
}

// ---------------------------------------------------------------------------
// Slicemaps and bitmasks as UINT channels
// ---------------------------------------------------------------------------

Result<std::string> encode_slicemap_exr(int width, int height, int words_per_column, const uint64_t* bits,
                                        const SlicemapExrOptions& options) {
  if (width < 1 || height < 1 || words_per_column < 1)
    return invalid("slicemap size " + std::to_string(width) + "x" + std::to_string(height) + "x" +
                   std::to_string(words_per_column) + " words is empty");
  if (words_per_column > (1 << 20)) return invalid("words_per_column is too large");
  if (!bits) return invalid("slicemap bits pointer is null");
  const int full = 2 * words_per_column;
  const int nc = options.num_channels == 0 ? full : options.num_channels;
  if (nc != full && nc != full - 1)
    return invalid("num_channels " + std::to_string(options.num_channels) + " does not fit " +
                   std::to_string(words_per_column) + " words per column (use " + std::to_string(full - 1) + " or " +
                   std::to_string(full) + ")");
  const size_t n = size_t(width) * size_t(height);
  const size_t wpc = size_t(words_per_column);
  if (nc == full - 1)
    for (size_t p = 0; p < n; ++p)
      if (bits[p * wpc + wpc - 1] >> 32)
        return invalid("pixel (" + std::to_string(p % size_t(width)) + ", " + std::to_string(p / size_t(width)) +
                       ") has bits set in the dropped high half of its last word");
  // Each channel is a strided view of the words (the low half of word w is channel 2w on a
  // little-endian machine): OpenEXR gathers the scanlines from them, no per-channel copy.
  static_assert(std::endian::native == std::endian::little, "the channel views assume little-endian words");
  try {
    Imf::Header header(width, height);
    header.compression() = to_imf(options.exr.compression);
    Imf::FrameBuffer fb;
    const size_t x_stride = wpc * sizeof(uint64_t), y_stride = x_stride * size_t(width);
    for (int c = 0; c < nc; ++c) {
      const std::string name = options.prefix + std::to_string(c);
      if (name.size() > 255) return invalid("EXR channel name longer than 255 bytes");
      header.channels().insert(name, Imf::Channel(Imf::UINT));
      const char* base = reinterpret_cast<const char*>(bits + c / 2) + (c % 2) * sizeof(uint32_t);
      fb.insert(name, Imf::Slice(Imf::UINT, const_cast<char*>(base), x_stride, y_stride));
    }
    return encode_framebuffer(header, fb, height);
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "out of memory while encoding an EXR image");
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("OpenEXR failed to encode: ") + e.what());
  }
}

Status write_slicemap_exr(const std::string& path, int width, int height, int words_per_column, const uint64_t* bits,
                          const SlicemapExrOptions& options) {
  Result<std::string> bytes = encode_slicemap_exr(width, height, words_per_column, bits, options);
  if (!bytes) {
    Status s = bytes.status();
    return Status(s.error(), s.message(), FileLoc{path});
  }
  return geom::write_file_atomic(path, *bytes);
}

Result<PackedBits> decode_slicemap_exr(std::string_view bytes, const std::string& name, const std::string& prefix,
                                       const ExrReadOptions& options) {
  Result<Image> img = decode_exr(bytes, name, options);
  if (!img) return img.status();
  // Channels named prefix + canonical decimal index (no sign, no leading 0).
  std::map<int, const ImageChannel*> by_index;
  for (const ImageChannel& c : img->channels) {
    if (c.name.size() <= prefix.size() || c.name.compare(0, prefix.size(), prefix) != 0) continue;
    std::string_view digits(c.name.data() + prefix.size(), c.name.size() - prefix.size());
    if (digits.size() > 1 && digits[0] == '0') continue;
    int idx = 0;
    auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), idx);
    if (ec != std::errc() || end != digits.data() + digits.size() || idx < 0) continue;
    by_index[idx] = &c;
  }
  if (by_index.empty() || by_index.begin()->first != 0)
    return geom::bad_input(
        "no UINT channel '" + prefix + "0' (slicemap channels are " + prefix + "0, " + prefix + "1, ...)",
        FileLoc{name});
  const int nc = int(by_index.size());
  if (by_index.rbegin()->first != nc - 1) {
    int missing = 0;
    while (by_index.count(missing)) ++missing;
    return geom::bad_input("slicemap channel '" + prefix + std::to_string(missing) + "' is missing but '" + prefix +
                               std::to_string(by_index.rbegin()->first) + "' exists",
                           FileLoc{name});
  }
  for (auto& [idx, c] : by_index)
    if (c->type != PixelType::kUint)
      return geom::bad_input("slicemap channel '" + c->name + "' is not UINT", FileLoc{name});
  PackedBits out;
  out.width = img->width;
  out.height = img->height;
  out.words_per_column = (nc + 1) / 2;
  const size_t n = size_t(out.width) * size_t(out.height);
  const size_t wpc = size_t(out.words_per_column);
  out.bits.assign(n * wpc, 0);
  for (auto& [idx, c] : by_index) {
    const size_t word = size_t(idx / 2);
    const int shift = (idx % 2) * 32;
    for (size_t p = 0; p < n; ++p) out.bits[p * wpc + word] |= uint64_t(c->u[p]) << shift;
  }
  return out;
}

Result<PackedBits> read_slicemap_exr(const std::string& path, const std::string& prefix,
                                     const ExrReadOptions& options) {
  return geom::decode_file(path, geom::kMaxFileBytes, decode_slicemap_exr, prefix, options);
}

}  // namespace vis
