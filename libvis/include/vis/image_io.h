#pragma once
/// Image and array files: OpenEXR (FLOAT, HALF and 32-bit UINT channels),
/// PNG previews, NumPy `.npy` arrays and binvox voxel grids.
///
/// Every reader loads the whole file with `geom::read_file` and parses it from
/// memory, so the byte offsets in its messages are exact; every writer encodes
/// to memory first and then calls `geom::write_file_atomic`, so a failed write
/// never leaves a truncated file behind (SPEC.md, "Conventions"). The
/// `encode_*` / `decode_*` functions are the same codecs without the file: a
/// decoder takes `name`, the file name its messages should carry.
///
/// Errors (never exceptions):
/// - kBadInput: malformed or inconsistent data; the message names the file
///   and, where the format allows, the byte offset (or line, for text headers).
/// - kUnsupported: a valid file this build does not read (deep or multi-part
///   EXR, subsampled EXR channels, non-cubic binvox, ...).
/// - kResourceLimit: the decoded data would exceed the caller's limit; said
///   before allocating.
/// - kInvalidArgument: a caller-supplied image, array or option is malformed.
/// - kIo: the file cannot be read or written.
///
/// Pixel layout for every image type here: row 0 is the top row, x runs to the
/// right, and pixel (x, y) is element `y * width + x` (times the channel count
/// for interleaved data) — the order of an EXR data window and of PNG rows.

#include <array>
#include <concepts>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "geom/enum_names.h"
#include "geom/status.h"

namespace vis {

// ---------------------------------------------------------------------------
// OpenEXR
// ---------------------------------------------------------------------------

/// Storage type of an EXR channel in the file.
enum class PixelType {
  kUint,   ///< 32-bit unsigned integer, stored bit-exactly (slicemaps, bitmasks)
  kHalf,   ///< IEEE 754 binary16; held in memory as float
  kFloat,  ///< IEEE 754 binary32
};

/// One channel of an EXR image. Exactly one of `u` / `f` holds the
/// `width * height` samples, in the pixel order described at the top:
/// `u` for kUint, `f` for kHalf and kFloat. The other vector is empty.
struct ImageChannel {
  std::string name;
  PixelType type = PixelType::kFloat;
  std::vector<uint32_t> u;  ///< kUint samples
  std::vector<float> f;  ///< kHalf / kFloat samples (kHalf: written rounded to nearest even, |v| ≥ 65520 → ±inf)
};

/// A flat (non-deep), single-part EXR image: the data window only.
struct Image {
  int width = 0;
  int height = 0;
  /// On read: in the file's order, which EXR defines as sorted by name
  /// (so "S10" comes before "S2"; look channels up by name).
  std::vector<ImageChannel> channels;

  /// The channel called `name`, or nullptr.
  const ImageChannel* find(std::string_view name) const;
  ImageChannel* find(std::string_view name);

  /// Adds a zero-filled channel of `width * height` samples and returns it
  /// (the reference is invalidated, like any into `channels`, when a later
  /// add_channel reallocates the vector). Precondition: width and height are
  /// set (VISCELL_CHECK).
  ImageChannel& add_channel(std::string name, PixelType type);
};

enum class ExrCompression {
  kNone,  ///< uncompressed scanlines
  kZip,   ///< zlib in blocks of 16 scanlines (lossless; the default)
  kPiz,   ///< wavelet + Huffman (lossless; often smaller for HALF/FLOAT)
  kRle,   ///< run lengths of bytes, one scanline per chunk (lossless; fast, larger than zip)
  kZips,  ///< zlib per scanline (lossless)
};
/// Names for command lines: none, zip, piz, rle, zips.
inline constexpr geom::EnumName<ExrCompression> kExrCompressionNames[] = {{ExrCompression::kNone, "none"},
                                                                          {ExrCompression::kZip, "zip"},
                                                                          {ExrCompression::kPiz, "piz"},
                                                                          {ExrCompression::kRle, "rle"},
                                                                          {ExrCompression::kZips, "zips"}};

struct ExrWriteOptions {
  ExrCompression compression = ExrCompression::kZip;
};

struct ExrReadOptions {
  /// Largest accepted width * height (data window). Larger → kResourceLimit.
  uint64_t max_pixels = uint64_t(1) << 30;
  /// Largest accepted decoded size in bytes (4 bytes per sample and channel,
  /// whatever the file type): the caller's memory limit. Larger → kResourceLimit.
  uint64_t max_bytes = uint64_t(8) << 30;
};

/// Encodes `image` as a single-part scanline EXR file in memory.
/// Display window = data window = (0,0)–(width−1,height−1).
/// Errors: kInvalidArgument when width or height < 1, there is no channel, a
/// name is empty or repeated, or a channel's sample vector does not hold
/// exactly width*height values of its type; kInternal if OpenEXR fails.
geom::Result<std::string> encode_exr(const Image& image, const ExrWriteOptions& options = {});
/// `encode_exr` + `geom::write_file_atomic(path, ...)`.
geom::Status write_exr(const std::string& path, const Image& image, const ExrWriteOptions& options = {});

/// Decodes a single-part flat EXR (scanline or tiled; for a multi-resolution
/// tiled file, level 0). HALF samples become the exactly equal floats.
/// Before OpenEXR sees the data, the header is walked here: the magic number,
/// every attribute's size against the bytes present, the data window, the
/// minimum file size implied by the chunk offset table, and the claimed pixel
/// data against what the compression method can decode from the file's size
/// (deflate at most ~1032:1, no compression 1:1, ...) are checked — a header
/// claiming 100000×100000 pixels in a small file is kBadInput, not an
/// allocation; then the limits of `options` (kResourceLimit). OpenEXR
/// exceptions become kBadInput with OpenEXR's message. The stream handed to
/// OpenEXR is not memory-mapped (see image_io_exr.cpp: OpenEXR 3.1 reads past
/// the buffer on some corrupt chunks otherwise).
/// Errors: kBadInput, kUnsupported (deep, multi-part, subsampled channels),
/// kResourceLimit.
geom::Result<Image> decode_exr(std::string_view bytes, const std::string& name, const ExrReadOptions& options = {});
/// `geom::read_file(path)` + `decode_exr`.
geom::Result<Image> read_exr(const std::string& path, const ExrReadOptions& options = {});

/// Bits per pixel packed as 64-bit words, the CPU form of a slicemap or of a
/// hidden-samples bitmask.
///
/// Word order: word w (0 ≤ w < words_per_column) of pixel (x, y) is
/// `bits[(y * width + x) * words_per_column + w]` — the C-order layout of a
/// uint64 array of shape (height, width, words_per_column) (SPEC.md's
/// `--out-hidden` array).
/// Bit order: cell (or sample) n of a pixel is bit n % 64 of word n / 64,
/// bit 0 being the least significant; for slicemaps cell 0 is the nearest.
///
/// In EXR this becomes UINT channels `<prefix>0`, `<prefix>1`, …, each holding
/// 32 cells: bit b of channel c is cell 32c + b. So channel 2w holds the low
/// 32 bits of word w and channel 2w + 1 its high 32 bits (SPEC.md, "Voxel
/// grids": the GPU slicemap layout).
struct PackedBits {
  int width = 0;
  int height = 0;
  int words_per_column = 0;
  std::vector<uint64_t> bits;  ///< width * height * words_per_column words
};

struct SlicemapExrOptions {
  ExrWriteOptions exr;
  std::string prefix = "S";  ///< channel names are prefix + decimal index
  /// Number of 32-bit channels to write: 0 = 2 * words_per_column; otherwise
  /// 2 * words_per_column − 1 or 2 * words_per_column (a depth that is an odd
  /// multiple of 32 drops the last, empty, high half: its bits must be 0).
  int num_channels = 0;
};

/// Writes `width * height * words_per_column` words (layout: `PackedBits`) as
/// UINT channels. Errors: kInvalidArgument for sizes < 1, a bad
/// `num_channels`, or bits set in a dropped high half; kIo.
geom::Status write_slicemap_exr(const std::string& path, int width, int height, int words_per_column,
                                const uint64_t* bits, const SlicemapExrOptions& options = {});
geom::Result<std::string> encode_slicemap_exr(int width, int height, int words_per_column, const uint64_t* bits,
                                              const SlicemapExrOptions& options = {});

/// Reads channels `<prefix>0 … <prefix>(n−1)` (other channels are ignored)
/// back into words: `words_per_column = ceil(n / 2)`; a missing high half
/// reads as 0. Errors: kBadInput when no `<prefix>0` channel exists, when the
/// indices are not contiguous from 0, or when one of them is not UINT; the
/// errors of `decode_exr`.
geom::Result<PackedBits> read_slicemap_exr(const std::string& path, const std::string& prefix = "S",
                                           const ExrReadOptions& options = {});
geom::Result<PackedBits> decode_slicemap_exr(std::string_view bytes, const std::string& name,
                                             const std::string& prefix = "S", const ExrReadOptions& options = {});

// ---------------------------------------------------------------------------
// PNG (previews)
// ---------------------------------------------------------------------------

/// An interleaved float image: `channels` = 1 (grey), 2 (grey + alpha),
/// 3 (RGB) or 4 (RGBA); `pixels[(y * width + x) * channels + c]`.
/// Values are stored sample values scaled to [0, 1]; no gamma or colour-space
/// conversion is applied in either direction.
struct PngImage {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<float> pixels;
};

/// Encodes 8 bits per sample. Each value v maps to floor(clamp(v, 0, 1) · 255
/// + 0.5) (computed in double); NaN maps to 0 (+inf to 255, −inf to 0).
/// Errors: kInvalidArgument for sizes < 1, channels outside 1..4 or a pixel
/// vector of the wrong size; kInternal if libpng fails.
geom::Result<std::string> encode_png(const PngImage& image);
geom::Status write_png(const std::string& path, const PngImage& image);

/// Perceptual colormaps for false-colour previews.
enum class Colormap {
  kViridis,  ///< matplotlib's viridis (Smith & van der Walt, CC0), 256 entries
  kGrey,     ///< entry i = (i, i, i)
};

/// The 256-entry table of `map`: entry i as 8-bit sRGB (R, G, B). For viridis
/// each entry is round(255 · matplotlib's `_viridis_data[i]`).
const std::array<std::array<uint8_t, 3>, 256>& colormap_table(Colormap map);

struct FalseColorOptions {
  Colormap colormap = Colormap::kViridis;
  /// Values are mapped to t = (v − lo) / (hi − lo), clamped to [0, 1].
  /// lo == hi is kInvalidArgument.
  float lo = 0.0f;
  float hi = 1.0f;
  /// Colour for NaN samples (default magenta, outside viridis).
  std::array<uint8_t, 3> nan_color = {255, 0, 255};
};

/// Encodes one float per pixel as an 8-bit RGB PNG through a colormap: entry
/// index = min(255, floor(t · 256)) (matplotlib's rule, so t = 0 gives the
/// first entry and t = 1 the last); ±inf clamp like finite values.
geom::Result<std::string> encode_false_color_png(int width, int height, std::span<const float> values,
                                                 const FalseColorOptions& options = {});
geom::Status write_false_color_png(const std::string& path, int width, int height, std::span<const float> values,
                                   const FalseColorOptions& options = {});

struct PngReadOptions {
  uint64_t max_pixels = uint64_t(1) << 30;  ///< width * height above this → kResourceLimit
};

/// Decodes any PNG: 1/2/4/8/16-bit grey, grey + alpha, RGB, RGBA and palette
/// images (palette → RGB, or RGBA when it has transparency; low bit depths are
/// expanded to 8 bits). A sample s of bit depth 8 becomes s / 255, of depth
/// 16 becomes s / 65535. Errors: kBadInput for a wrong signature, an IHDR
/// size that the file's bytes cannot inflate to (deflate: at most ~1032:1;
/// checked before allocating), or any libpng error (CRC, truncation, bad
/// chunk), with the byte offset where decoding stopped; kResourceLimit.
geom::Result<PngImage> decode_png(std::string_view bytes, const std::string& name, const PngReadOptions& options = {});
geom::Result<PngImage> read_png(const std::string& path, const PngReadOptions& options = {});

// ---------------------------------------------------------------------------
// NumPy .npy
// ---------------------------------------------------------------------------

/// Element types of .npy arrays handled here. The order matches the
/// alternatives of `NpyArray::Data`.
enum class NpyDType { kUint8, kUint32, kUint64, kFloat32, kFloat64 };

template <class T>
concept NpyScalar = std::same_as<T, uint8_t> || std::same_as<T, uint32_t> || std::same_as<T, uint64_t> ||
    std::same_as<T, float> || std::same_as<T, double>;

/// An n-dimensional C-order array. `values` holds prod(shape) elements
/// (1 for shape {} — a 0-d array).
struct NpyArray {
  using Data = std::variant<std::vector<uint8_t>, std::vector<uint32_t>, std::vector<uint64_t>, std::vector<float>,
                            std::vector<double>>;
  std::vector<uint64_t> shape;
  Data values;
  /// The file's dtype was bool ('|b1'; values are 0 or 1). When writing, a
  /// uint8 array with this flag set is written as '|b1' (values must be 0/1).
  bool is_bool = false;

  NpyDType dtype() const { return NpyDType(values.index()); }
  uint64_t element_count() const;
  /// The values as T, or nullptr when the dtype is another.
  template <NpyScalar T>
  const std::vector<T>* get() const {
    return std::get_if<std::vector<T>>(&values);
  }
};

struct NpyReadOptions {
  uint64_t max_bytes = uint64_t(16) << 30;  ///< file size limit (geom::read_file)
};

/// Decodes format versions 1.0, 2.0 and 3.0. The header dictionary must have
/// exactly the keys 'descr', 'fortran_order' and 'shape' (in any order, as
/// NumPy requires). Accepted descr: '|u1' / '|b1' (bool, read as uint8 with
/// `is_bool`), '<u4' '<u8' '<f4' '<f8', and their big-endian forms '>u4' … (byte
/// swapped on read); '=' means little-endian here; for 1-byte types any of
/// '|', '<', '>', '=' is accepted. The data size implied by the shape must
/// equal the bytes after the header — checked before anything is allocated.
/// Errors: kBadInput (magic, version, header syntax, unknown dtype,
/// "fortran order not supported", size mismatch naming both sizes), with the
/// byte offset.
geom::Result<NpyArray> decode_npy(std::string_view bytes, const std::string& name);
geom::Result<NpyArray> read_npy(const std::string& path, const NpyReadOptions& options = {});

/// Encodes format 1.0 (2.0 only when the header would exceed 65535 bytes, as
/// NumPy does), little-endian, C order, with the header padded by spaces and
/// a final '\n' so the data starts at a multiple of 64 bytes (NEP 1).
/// Errors: kInvalidArgument when values.size() != prod(shape), or a bool
/// array holds a value other than 0/1.
template <NpyScalar T>
geom::Result<std::string> encode_npy(std::span<const uint64_t> shape, std::span<const T> values);
/// The header alone (magic, version, padded dict), for writers that stream the data after it.
std::string encode_npy_header(std::string_view descr, std::span<const uint64_t> shape);
geom::Result<std::string> encode_npy(const NpyArray& array);

template <NpyScalar T>
geom::Status write_npy(const std::string& path, std::span<const uint64_t> shape, std::span<const T> values);
geom::Status write_npy(const std::string& path, const NpyArray& array);

// ---------------------------------------------------------------------------
// binvox v1
// ---------------------------------------------------------------------------

/// A voxel grid in our (i, j, k) convention (SPEC.md, "Voxel grids"):
/// `voxels[(i * ny + j) * nz + k]` is 0 or 1 — the C-order layout of a uint8
/// array of shape (NX, NY, NZ), as in `.npy` output.
///
/// binvox stores a cube of `dim³` voxels; voxel (x, y, z) is byte-run element
/// `x * dim * dim + z * dim + y` (y runs fastest, then z, then x), and its
/// world position is `translate + scale * ((x, y, z) + 0.5) / dim`. Here binvox
/// x, y, z are our i, j, k. For a grid with cubic voxels of edge h and min
/// corner m: translate = m and scale = dim · h.
struct VoxelGrid {
  std::array<int, 3> dims = {0, 0, 0};  ///< NX, NY, NZ
  std::vector<uint8_t> voxels;
  std::array<double, 3> translate = {0.0, 0.0, 0.0};
  double scale = 1.0;
};

/// Encodes `grid` as binvox v1. binvox defines only cubic grids: a non-cubic
/// grid is padded with empty voxels to dim = max(NX, NY, NZ) at the high end
/// of each axis (voxel (i, j, k) keeps its index). `translate`/`scale` are
/// written as given (shortest text that reads back to the same double), so
/// they describe the padded cube.
/// Errors: kInvalidArgument when a dim is < 1 or > 65535, voxels.size() is
/// not NX·NY·NZ, or a voxel is neither 0 nor 1.
geom::Result<std::string> encode_binvox(const VoxelGrid& grid);
/// The text header up to and including "data\n" (numbers as encode_binvox writes them).
std::string encode_binvox_header(int dim, const std::array<double, 3>& translate, double scale);
geom::Status write_binvox(const std::string& path, const VoxelGrid& grid);

struct BinvoxReadOptions {
  /// If not {0,0,0}: crop the cube to these (NX, NY, NZ) — the dims the grid
  /// had before padding. Each must be ≤ dim, and every voxel outside the crop
  /// must be empty (else kBadInput naming the voxel).
  std::array<int, 3> crop_to = {0, 0, 0};
  uint64_t max_voxels = uint64_t(1) << 32;  ///< dim³ above this → kResourceLimit
};

/// Decodes binvox v1: text header `#binvox 1`, then `dim d d d`, `translate x y
/// z`, `scale s` lines (any order; translate and scale optional, defaulting to
/// 0 and 1; lines starting with '#' are skipped), then `data` and run-length
/// (value, count) byte pairs. Errors (kBadInput, with the line or byte): bad
/// magic or version, unknown keyword, bad numbers, a value other than 0/1, a
/// count of 0, a run overflowing the grid, truncated data, bytes after the
/// last voxel; kUnsupported for non-cubic dims (binvox defines none);
/// kResourceLimit.
geom::Result<VoxelGrid> decode_binvox(std::string_view bytes, const std::string& name,
                                      const BinvoxReadOptions& options = {});
geom::Result<VoxelGrid> read_binvox(const std::string& path, const BinvoxReadOptions& options = {});

}  // namespace vis
