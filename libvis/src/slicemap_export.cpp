// .npy (dense or bit-packed) and binvox streamed from a slicemap's words (vis/slicemap_export.h).
#include "vis/slicemap_export.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <future>
#include <optional>
#include <vector>

#include "geom/file_util.h"
#include "slicemap_rows.h"
#include "vis/image_io.h"

namespace vis {

using geom::Error;
using geom::Status;

namespace {

static_assert(std::endian::native == std::endian::little, "the writers copy little-endian words as bytes");

// Byte b of kSpread[x] is bit b of x: eight voxels of a word become eight 0/1 bytes at once.
constexpr std::array<uint64_t, 256> make_spread() {
  std::array<uint64_t, 256> t{};
  for (int x = 0; x < 256; ++x)
    for (int b = 0; b < 8; ++b)
      if ((x >> b) & 1) t[size_t(x)] |= uint64_t(1) << (8 * b);
  return t;
}
constexpr std::array<uint64_t, 256> kSpread = make_spread();

void spread_row(const uint64_t* words, int n, uint8_t* out) {
  int k = 0;
  for (int w = 0; k < n; ++w) {
    uint64_t bytes[8];
    for (int m = 0; m < 8; ++m) bytes[m] = kSpread[(words[w] >> (8 * m)) & 0xff];
    const int take = std::min(64, n - k);
    std::memcpy(out + k, bytes, size_t(take));
    k += take;
  }
}

// Planes of about this many bytes go to the disk at once, while the next ones are unpacked.
constexpr size_t kChunkBytes = size_t(16) << 20;

// Writes chunks in the background: one write in flight while the caller fills the other buffer.
class DoubleBufferedWriter {
 public:
  explicit DoubleBufferedWriter(geom::AtomicWriter& w) : w_(w) {}
  ~DoubleBufferedWriter() {
    if (pending_.valid()) pending_.wait();
  }
  std::vector<uint8_t>& next_buffer() { return buffers_[current_]; }
  // Queues next_buffer() for writing; the previous write must have succeeded.
  Status submit() {
    VISCELL_RETURN_IF_ERROR(wait());
    std::vector<uint8_t>* b = &buffers_[current_];
    pending_ = std::async(std::launch::async, [this, b] { return w_.write(b->data(), b->size()); });
    current_ ^= 1;
    return Status::ok();
  }
  Status wait() {
    if (!pending_.valid()) return Status::ok();
    return pending_.get();
  }

 private:
  geom::AtomicWriter& w_;
  std::vector<uint8_t> buffers_[2];
  int current_ = 0;
  std::future<Status> pending_;
};

}  // namespace

Status write_slicemap_npy(const std::string& path, const Slicemap& s, bool packed) {
  const auto& res = s.grid().res;
  const int nx = res[0], ny = res[1], nz = res[2];
  const size_t row_bytes = packed ? size_t(nz + 7) / 8 : size_t(nz);
  const uint64_t shape[3] = {uint64_t(nx), uint64_t(ny), uint64_t(row_bytes)};
  geom::Result<geom::AtomicWriter> w = geom::AtomicWriter::open(path);
  if (!w) return w.status();
  VISCELL_RETURN_IF_ERROR(w->write(encode_npy_header("|u1", shape)));
  // With z as the column axis (u = x, v = y) a row is a column's words, read in place (one copy
  // fewer); otherwise the slab transposes 64 slow indices at a time.
  const bool rows_are_columns = s.grid().axis == 2;
  std::optional<detail::RowSlab> slab;
  if (!rows_are_columns) slab.emplace(s, std::array<int, 3>{0, 1, 2});
  const int words = (nz + 63) / 64;
  const uint64_t last_mask = (nz % 64) ? (uint64_t(1) << (nz % 64)) - 1 : ~uint64_t(0);
  // Row (x, y) into dst: the column's bits past nz are not part of the grid (masked, as the slab does).
  auto put_column = [&](int x, int y, uint8_t* dst) {
    const uint64_t* col = s.column(x, y);
    const uint64_t last = col[words - 1] & last_mask;
    const size_t full = size_t(words - 1);
    if (packed) {
      std::memcpy(dst, col, full * 8);
      std::memcpy(dst + full * 8, &last, row_bytes - full * 8);
    } else {
      spread_row(col, int(64 * full), dst);
      spread_row(&last, nz - int(64 * full), dst + 64 * full);
    }
  };
  const size_t plane_bytes = size_t(ny) * row_bytes;
  const int planes_per_chunk = int(std::clamp<size_t>(kChunkBytes / std::max<size_t>(plane_bytes, 1), 1, 64));
  DoubleBufferedWriter out(*w);
  for (int x0 = 0; x0 < nx; x0 += detail::RowSlab::kHeight) {
    if (slab) slab->fill(x0);
    const int height = std::min(detail::RowSlab::kHeight, nx - x0);
    for (int p0 = 0; p0 < height; p0 += planes_per_chunk) {
      const int planes = std::min(planes_per_chunk, height - p0);
      std::vector<uint8_t>& buf = out.next_buffer();
      buf.resize(size_t(planes) * plane_bytes);
      tbb::parallel_for(0, planes * ny, [&](int task) {
        const int xl = p0 + task / ny, y = task % ny;
        uint8_t* dst = buf.data() + size_t(task) * row_bytes;
        if (!slab) put_column(x0 + xl, y, dst);
        else if (packed) std::memcpy(dst, slab->row(xl, y), row_bytes);
        else spread_row(slab->row(xl, y), nz, dst);
      });
      VISCELL_RETURN_IF_ERROR(out.submit());
    }
  }
  VISCELL_RETURN_IF_ERROR(out.wait());
  return w->commit();
}

namespace {

struct Run {
  uint8_t value;
  uint64_t length;
};

void add_run(std::vector<Run>& runs, uint8_t v, uint64_t n) {
  if (n == 0) return;
  if (!runs.empty() && runs.back().value == v) runs.back().length += n;
  else runs.push_back({v, n});
}

// The runs of the low `n` bits of `word` (bit 0 first): whole words at once, else one run per change.
void add_word(std::vector<Run>& runs, uint64_t word, int n) {
  const uint64_t mask = n == 64 ? ~uint64_t(0) : (uint64_t(1) << n) - 1;
  word &= mask;
  if (word == 0 || word == mask) return add_run(runs, word ? 1 : 0, uint64_t(n));
  int pos = 0;
  while (pos < n) {
    const uint64_t rest = word >> pos;
    const uint8_t bit = rest & 1;
    const uint64_t other = bit ? ~rest : rest;  // first set bit of `other`: where the run ends
    const int len = other == 0 ? 64 - pos : std::countr_zero(other);
    const int take = std::min(len, n - pos);
    add_run(runs, bit, uint64_t(take));
    pos += take;
  }
}

}  // namespace

Status write_slicemap_binvox(const std::string& path, const Slicemap& s, const std::array<double, 3>& translate,
                             double scale) {
  const auto& res = s.grid().res;
  const int nx = res[0], ny = res[1], nz = res[2];
  for (int d : res)
    if (d > 65535)
      return Status(Error::kInvalidArgument, "binvox grid dims must be at most 65535", geom::FileLoc{path});
  const int dim = std::max({nx, ny, nz});
  geom::Result<geom::AtomicWriter> w = geom::AtomicWriter::open(path);
  if (!w) return w.status();
  VISCELL_RETURN_IF_ERROR(w->write(encode_binvox_header(dim, translate, scale)));
  // binvox order: x slowest, then z, then y fastest (our i, k, j).
  detail::RowSlab slab(s, {0, 2, 1});
  std::vector<std::vector<Run>> plane_runs(detail::RowSlab::kHeight);
  Run current{0, 0};
  std::string bytes;
  // Greedy runs of at most 255, as a voxel-by-voxel encoder writes them.
  auto write_current = [&]() {
    for (uint64_t n = current.length; n > 0;) {
      const uint64_t c = std::min<uint64_t>(n, 255);
      bytes += char(current.value);
      bytes += char(c);
      n -= c;
    }
  };
  auto emit = [&](const Run& r) {
    if (r.length == 0) return;
    if (current.length > 0 && current.value != r.value) {
      write_current();
      current = {r.value, 0};
    }
    current.value = r.value;
    current.length += r.length;
  };
  auto flush_bytes = [&]() -> Status {
    Status st = w->write(bytes);
    bytes.clear();
    return st;
  };
  for (int x0 = 0; x0 < nx; x0 += detail::RowSlab::kHeight) {
    slab.fill(x0);
    const int height = std::min(detail::RowSlab::kHeight, nx - x0);
    tbb::parallel_for(0, height, [&](int xl) {
      std::vector<Run>& runs = plane_runs[size_t(xl)];
      runs.clear();
      for (int z = 0; z < dim; ++z) {
        if (z < nz) {
          const uint64_t* row = slab.row(xl, z);
          for (int wi = 0; wi * 64 < ny; ++wi) add_word(runs, row[wi], std::min(64, ny - wi * 64));
          add_run(runs, 0, uint64_t(dim - ny));
        } else {
          add_run(runs, 0, uint64_t(dim));
        }
      }
    });
    for (int xl = 0; xl < height; ++xl)
      for (const Run& r : plane_runs[size_t(xl)]) emit(r);
    if (bytes.size() >= kChunkBytes) VISCELL_RETURN_IF_ERROR(flush_bytes());
  }
  emit({0, uint64_t(dim - nx) * uint64_t(dim) * uint64_t(dim)});
  write_current();
  VISCELL_RETURN_IF_ERROR(flush_bytes());
  return w->commit();
}

}  // namespace vis
