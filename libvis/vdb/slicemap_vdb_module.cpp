// viscell_vdb.so: a slicemap as an OpenVDB BoolGrid, built 8³ leaf by 8³ leaf straight from the column
// words, in parallel, and serialized in memory (the module interface: libvis/src/slicemap_vdb_module.h;
// the loader and the file write: libvis/src/slicemap_vdb.cpp).
#include "slicemap_vdb_module.h"

#include <openvdb/io/Archive.h>
#include <openvdb/math/Maps.h>
#include <openvdb/math/Transform.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/ValueAccessor.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <streambuf>
#include <vector>

namespace vis::detail {
namespace {

using BoolLeaf = openvdb::BoolTree::LeafNodeType;
static_assert(BoolLeaf::DIM == 8 && BoolLeaf::NodeMaskType::WORD_COUNT == 8,
              "one 64-bit word of a leaf's masks per local x: bit 8y + z");

void init_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// Transpose of an 8×8 bit matrix held as bytes: bit c of byte r moves to bit r of byte c.
uint64_t transpose8(uint64_t x) {
  uint64_t t = (x ^ (x >> 7)) & 0x00AA00AA00AA00AAull;
  x ^= t ^ (t << 7);
  t = (x ^ (x >> 14)) & 0x0000CCCC0000CCCCull;
  x ^= t ^ (t << 14);
  t = (x ^ (x >> 28)) & 0x00000000F0F0F0F0ull;
  x ^= t ^ (t << 28);
  return x;
}

// What one 8×8 block of columns contributes: partial leaves, and the origins of full 8³ blocks (tiles).
struct BlockNodes {
  std::vector<std::unique_ptr<BoolLeaf>> leaves;
  std::vector<openvdb::Coord> full;
};

// The leaves of the columns (8·bu .. 8·bu + 7, 8·bv .. 8·bv + 7). A leaf's value and active masks are
// both the set voxels: word x (local x) holds bit 8y + z for local (y, z) (LeafNode::coordToOffset).
void build_block(const VdbEncodeInput& in, int bu, int bv, BlockNodes& out) {
  const int nw = in.words_per_column, depth = in.depth;
  const uint64_t* cols[64];  // cols[du + 8·dv]; nullptr past the grid's edge
  for (int dv = 0; dv < 8; ++dv)
    for (int du = 0; du < 8; ++du) {
      const int u = 8 * bu + du, v = 8 * bv + dv;
      cols[du + 8 * dv] = u < in.width && v < in.height
                              ? in.words + (uint64_t(v) * uint64_t(in.width) + uint64_t(u)) * uint64_t(nw)
                              : nullptr;
    }
  for (int w = 0; w < nw; ++w) {
    uint64_t cw[64], any = 0;  // word w of the 64 columns (0 past the edge)
    for (int c = 0; c < 64; ++c) any |= cw[c] = cols[c] ? cols[c][w] : 0;
    if (any == 0) continue;  // 64 cells of all 64 columns empty: one check
    for (int m = 0; m < 8; ++m) {
      const int sb = 8 * w + m;  // slice block: cells 8·sb .. 8·sb + 7
      if (8 * sb >= depth) break;
      if (((any >> (8 * m)) & 0xff) == 0) continue;
      const uint64_t keep = depth - 8 * sb >= 8 ? 0xff : (uint64_t(1) << (depth - 8 * sb)) - 1;
      auto byte = [&](int du, int dv) -> uint64_t { return (cw[du + 8 * dv] >> (8 * m)) & keep; };
      uint64_t word[8] = {};
      switch (in.axis) {
        case 2:  // (u, v, s) = (x, y, z): byte (du, dv) is row y = dv of word x = du
          for (int du = 0; du < 8; ++du)
            for (int dv = 0; dv < 8; ++dv) word[du] |= byte(du, dv) << (8 * dv);
          break;
        case 0:  // (u, v, s) = (y, z, x): per y = du, bytes z = dv of x bits, transposed to bytes x of z bits
          for (int du = 0; du < 8; ++du) {
            uint64_t zx = 0;
            for (int dv = 0; dv < 8; ++dv) zx |= byte(du, dv) << (8 * dv);
            const uint64_t xz = transpose8(zx);
            for (int x = 0; x < 8; ++x) word[x] |= ((xz >> (8 * x)) & 0xff) << (8 * du);
          }
          break;
        default:  // 1: (u, v, s) = (z, x, y): per x = dv, bytes z = du of y bits, transposed: bytes y of z bits
          for (int dv = 0; dv < 8; ++dv) {
            uint64_t zy = 0;
            for (int du = 0; du < 8; ++du) zy |= byte(du, dv) << (8 * du);
            word[dv] = transpose8(zy);
          }
          break;
      }
      uint64_t all = ~uint64_t(0), some = 0;
      for (uint64_t x : word) all &= x, some |= x;
      if (some == 0) continue;
      openvdb::Coord origin;  // GridSpec::to_voxel(8·bu, 8·bv, 8·sb)
      origin[(in.axis + 1) % 3] = 8 * bu;
      origin[(in.axis + 2) % 3] = 8 * bv;
      origin[in.axis] = 8 * sb;
      if (all == ~uint64_t(0)) {
        out.full.push_back(origin);
        continue;
      }
      auto leaf = std::make_unique<BoolLeaf>(origin, false, false);
      uint64_t* values = leaf->buffer().data();
      for (int x = 0; x < 8; ++x) {
        values[x] = word[x];
        leaf->getValueMask().getWord<uint64_t>(openvdb::Index(x)) = word[x];
      }
      out.leaves.push_back(std::move(leaf));
    }
  }
}

// The set voxels as a tree: blocks of columns in parallel, a band of block rows at a time, inserted in a
// fixed order (the tree does not depend on it anyway), then full 8³ tiles merged upwards (tools::prune).
openvdb::BoolTree::Ptr build_tree(const VdbEncodeInput& in) {
  auto tree = std::make_shared<openvdb::BoolTree>(false);
  openvdb::tree::ValueAccessor<openvdb::BoolTree> acc(*tree);
  const int bw = (in.width + 7) / 8, bh = (in.height + 7) / 8;
  const int rows_per_band = std::max(1, 4096 / bw);
  std::vector<BlockNodes> band;
  for (int bv0 = 0; bv0 < bh; bv0 += rows_per_band) {
    const int rows = std::min(rows_per_band, bh - bv0);
    band.clear();
    band.resize(size_t(rows) * size_t(bw));
    tbb::parallel_for(size_t(0), band.size(),
                      [&](size_t b) { build_block(in, int(b % size_t(bw)), bv0 + int(b / size_t(bw)), band[b]); });
    for (BlockNodes& b : band) {
      for (auto& leaf : b.leaves) acc.addLeaf(leaf.release());
      for (const openvdb::Coord& c : b.full) acc.addTile(/*level=*/1, c, true, true);
    }
  }
  openvdb::tools::prune(*tree);
  return tree;
}

// Index (i, j, k) to world min + (i + 0.5, j + 0.5, k + 0.5) · h: OpenVDB's voxel centres are at the
// integer index coordinates. A scale map, then postTranslate, so that the scale and the translation are
// the grid's doubles: Transform(map) of a translated map or of a matrix simplifies it through its matrix
// and recomputes the scale as (h + t) − t, a few ulps of t off.
openvdb::math::Transform::Ptr voxel_transform(const VdbEncodeInput& in) {
  const openvdb::Vec3d h(in.cell[0], in.cell[1], in.cell[2]);
  const openvdb::Vec3d t(in.min[0] + 0.5 * h[0], in.min[1] + 0.5 * h[1], in.min[2] + 0.5 * h[2]);
  openvdb::math::Transform::Ptr tr =
      h[0] == h[1] && h[0] == h[2]
          ? openvdb::math::Transform::createLinearTransform(h[0])  // UniformScaleMap, then UniformScaleTranslateMap
          : std::make_shared<openvdb::math::Transform>(std::make_shared<openvdb::math::ScaleMap>(h));
  tr->postTranslate(t);  // ScaleTranslateMap(h, t)
  return tr;
}

// An in-memory std::streambuf that can seek back: Archive::write with seekable = true (what io::File
// writes, with the grid offsets readers use to skip grids) back-patches each grid's offsets.
class SeekableBytes : public std::streambuf {
 public:
  std::string bytes;

 protected:
  std::streamsize xsputn(const char* p, std::streamsize n) override {
    if (pos_ + size_t(n) > bytes.size()) bytes.resize(pos_ + size_t(n));
    std::memcpy(bytes.data() + pos_, p, size_t(n));
    pos_ += size_t(n);
    return n;
  }
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    xsputn(&ch, 1);
    return c;
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    const off_type base = dir == std::ios_base::beg   ? 0
                          : dir == std::ios_base::cur ? off_type(pos_)
                                                      : off_type(bytes.size());
    const off_type p = base + off;
    if (!(which & std::ios_base::out) || p < 0 || p > off_type(bytes.size())) return pos_type(off_type(-1));
    pos_ = size_t(p);
    return pos_type(p);
  }
  pos_type seekpos(pos_type p, std::ios_base::openmode which) override {
    return seekoff(off_type(p), std::ios_base::beg, which);
  }

 private:
  size_t pos_ = 0;
};

// io::File's own writer (Archive::write, protected) on any seekable stream.
class StreamArchive : public openvdb::io::Archive {
 public:
  void write_seekable(std::ostream& os, const openvdb::GridCPtrVec& grids) const {
    Archive::write(os, grids, /*seekable=*/true, openvdb::MetaMap());
  }
};

// The file header's 36-character UUID (after magic, format version, library version and the offsets
// flag): OpenVDB writes a random one (a time-seeded one in 10.0), which would make every file
// different. It becomes a digest of the rest of the file, formatted as an RFC 9562 version-8 UUID:
// the same voxels give the same bytes, different files still get different UUIDs (what readers use
// them for: telling files apart, Archive::isIdentical).
constexpr size_t kUuidOffset = 8 + 4 + 4 + 4 + 1, kUuidChars = 36;

uint64_t fmix64(uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  return h ^ (h >> 33);
}

// 128 bits of [p, p + n): 1 MiB chunks hashed in parallel, combined in order (any thread count, the same digest).
std::array<uint64_t, 2> digest(const char* p, size_t n) {
  constexpr size_t kChunk = size_t(1) << 20;
  const size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::array<uint64_t, 2>> part(chunks);
  tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
    const char* q = p + c * kChunk;
    const size_t len = std::min(kChunk, n - c * kChunk);
    uint64_t a = 0x243f6a8885a308d3ull, b = 0x13198a2e03707344ull;
    size_t i = 0;
    for (; i + 8 <= len; i += 8) {
      uint64_t w;
      std::memcpy(&w, q + i, 8);
      a = std::rotl((a ^ w) * 0x9e3779b97f4a7c15ull, 31);
      b = std::rotl(b + w, 29) * 0xc2b2ae3d27d4eb4full;
    }
    uint64_t tail = 0;
    std::memcpy(&tail, q + i, len - i);
    part[c] = {fmix64(a ^ tail ^ len), fmix64(b + tail + (c << 20))};
  });
  uint64_t a = fmix64(n), b = fmix64(~n);
  for (const auto& d : part) {
    a = fmix64(a ^ d[0]) + d[1];
    b = fmix64(b + d[1]) ^ d[0];
  }
  return {a, b};
}

bool stamp_uuid(std::string& bytes) {
  if (bytes.size() < kUuidOffset + kUuidChars) return false;
  int32_t magic;
  std::memcpy(&magic, bytes.data(), sizeof magic);
  char* u = bytes.data() + kUuidOffset;
  if (magic != openvdb::OPENVDB_MAGIC || u[8] != '-' || u[13] != '-' || u[18] != '-' || u[23] != '-') return false;
  std::array<uint64_t, 2> d = digest(bytes.data() + kUuidOffset + kUuidChars, bytes.size() - kUuidOffset - kUuidChars);
  d[0] = (d[0] & ~0xf000ull) | 0x8000ull;                      // version 8
  d[1] = (d[1] & ~(uint64_t(3) << 62)) | (uint64_t(2) << 62);  // variant 10
  static const char hex[] = "0123456789abcdef";
  int nibble = 0;
  for (size_t c = 0; c < kUuidChars; ++c) {
    if (c == 8 || c == 13 || c == 18 || c == 23) continue;
    const uint64_t word = d[nibble / 16];
    u[c] = hex[(word >> (60 - 4 * (nibble % 16))) & 0xf];
    ++nibble;
  }
  return true;
}

}  // namespace
}  // namespace vis::detail

using vis::detail::VdbEncodeInput;
using vis::detail::VdbEncodeResult;

extern "C" __attribute__((visibility("default"))) VdbEncodeResult viscell_vdb_encode(
    const VdbEncodeInput& in, std::string& bytes, std::shared_ptr<const void>& keep_alive, std::string& error) {
  using namespace vis::detail;
  if (in.abi != kVdbModuleAbi) {
    error = "viscell_vdb.so has interface version " + std::to_string(kVdbModuleAbi) + ", the caller " +
            std::to_string(in.abi) + ": rebuild viscell";
    return VdbEncodeResult::kAbiMismatch;
  }
  try {
    init_openvdb();
    openvdb::BoolGrid::Ptr grid = openvdb::BoolGrid::create(build_tree(in));
    grid->setName(in.grid_name);
    // GRID_UNKNOWN (Houdini's "other"): fog volumes are float densities in [0, 1] (tools::CheckFogVolume
    // rejects other value types) and level sets signed distances; a mask is recognised by its value type,
    // bool, which Houdini and Blender load as a boolean grid. Active and true are the same voxels.
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    grid->setTransform(voxel_transform(in));
    grid->setCreator("viscell");
    // The whole grid's box (the file_bbox_* statistics cover only the set voxels).
    grid->insertMeta("grid_res", openvdb::Vec3IMetadata(openvdb::Vec3i(in.res[0], in.res[1], in.res[2])));
    grid->insertMeta("grid_min", openvdb::Vec3DMetadata(openvdb::Vec3d(in.min[0], in.min[1], in.min[2])));
    grid->insertMeta("grid_max", openvdb::Vec3DMetadata(openvdb::Vec3d(in.max[0], in.max[1], in.max[2])));
    SeekableBytes buf;
    // A bool leaf is written uncompressed: its active mask twice, origin and values (204 bytes).
    buf.bytes.reserve(size_t(grid->tree().leafCount()) * 208 + (size_t(1) << 16));
    std::ostream os(&buf);
    StreamArchive().write_seekable(os, openvdb::GridCPtrVec{grid});
    if (!os) {
      error = "OpenVDB failed to serialize the grid";
      return VdbEncodeResult::kFailed;
    }
    if (!stamp_uuid(buf.bytes)) {
      error = "unexpected OpenVDB file header layout (no UUID at byte 21)";
      return VdbEncodeResult::kFailed;
    }
    bytes = std::move(buf.bytes);
    keep_alive = std::move(grid);
    return VdbEncodeResult::kOk;
  } catch (const std::bad_alloc&) {
    error = "out of memory while building the OpenVDB grid";
    return VdbEncodeResult::kOutOfMemory;
  } catch (const std::exception& e) {
    error = std::string("OpenVDB failed: ") + e.what();
    return VdbEncodeResult::kFailed;
  }
}
