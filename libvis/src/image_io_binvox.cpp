// binvox v1 voxel files (Patrick Min's format: text header, then run-length
// (value, count) byte pairs over a dim³ cube, y fastest, then z, then x).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

#include "geom/file_util.h"
#include "vis/image_io.h"

namespace vis {

using geom::Error;
using geom::FileLoc;
using geom::Result;
using geom::Status;

namespace {

// Shortest text that parses back to the same double.
std::string number_text(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : std::string("0");
}

bool parse_int(std::string_view tok, int64_t& out) {
  auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return ec == std::errc() && end == tok.data() + tok.size();
}

bool parse_double(std::string_view tok, double& out) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return ec == std::errc() && end == tok.data() + tok.size() && std::isfinite(out);
}

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> toks;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) toks.push_back(line.substr(start, i - start));
  }
  return toks;
}

std::string voxel_text(int i, int j, int k) {
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on a chain of operator+.
  std::string s = "(";
  s += std::to_string(i);
  s += ", ";
  s += std::to_string(j);
  s += ", ";
  s += std::to_string(k);
  s += ")";
  return s;
}

}  // namespace

std::string encode_binvox_header(int dim, const std::array<double, 3>& translate, double scale) {
  return "#binvox 1\ndim " + std::to_string(dim) + " " + std::to_string(dim) + " " + std::to_string(dim) +
         "\ntranslate " + number_text(translate[0]) + " " + number_text(translate[1]) + " " +
         number_text(translate[2]) + "\nscale " + number_text(scale) + "\ndata\n";
}

Result<std::string> encode_binvox(const VoxelGrid& grid) {
  const auto [nx, ny, nz] = grid.dims;
  for (int d : grid.dims)
    if (d < 1 || d > 65535)
      return Status(Error::kInvalidArgument, "binvox grid dims must be in 1..65535, got " + voxel_text(nx, ny, nz));
  const uint64_t count = uint64_t(nx) * uint64_t(ny) * uint64_t(nz);
  if (grid.voxels.size() != count)
    return Status(Error::kInvalidArgument, "voxel grid of dims " + voxel_text(nx, ny, nz) + " holds " +
                                               std::to_string(grid.voxels.size()) + " voxels, expected " +
                                               std::to_string(count));
  for (size_t n = 0; n < grid.voxels.size(); ++n)
    if (grid.voxels[n] > 1)
      return Status(Error::kInvalidArgument, "voxel " + std::to_string(n) + " holds " + std::to_string(grid.voxels[n]) +
                                                 "; binvox voxels are 0 or 1");
  for (double t : grid.translate)
    if (!std::isfinite(t)) return Status(Error::kInvalidArgument, "binvox translate must be finite");
  if (!std::isfinite(grid.scale)) return Status(Error::kInvalidArgument, "binvox scale must be finite");
  const uint64_t dim = uint64_t(std::max({nx, ny, nz}));
  if (dim * dim * dim > (uint64_t(1) << 36))
    return Status(Error::kResourceLimit, "padding " + voxel_text(nx, ny, nz) + " to a binvox cube of dim " +
                                             std::to_string(dim) + " needs too many voxels");

  std::string out = encode_binvox_header(int(dim), grid.translate, grid.scale);
  uint8_t value = 0;
  unsigned run = 0;
  auto push = [&](uint8_t v) {
    if (run > 0 && (v != value || run == 255)) {
      out += char(value);
      out += char(run);
      run = 0;
    }
    value = v;
    ++run;
  };
  // binvox order: x slowest, then z, then y fastest; our (i, j, k) = (x, y, z).
  for (uint64_t x = 0; x < dim; ++x)
    for (uint64_t z = 0; z < dim; ++z)
      for (uint64_t y = 0; y < dim; ++y) {
        const bool inside = x < uint64_t(nx) && y < uint64_t(ny) && z < uint64_t(nz);
        push(inside ? grid.voxels[size_t((x * uint64_t(ny) + y) * uint64_t(nz) + z)] : 0);
      }
  out += char(value);
  out += char(run);
  return out;
}

Status write_binvox(const std::string& path, const VoxelGrid& grid) {
  Result<std::string> bytes = encode_binvox(grid);
  if (!bytes) return Status(bytes.status().error(), bytes.status().message(), FileLoc{path});
  return geom::write_file_atomic(path, *bytes);
}

Result<VoxelGrid> decode_binvox(std::string_view bytes, const std::string& name, const BinvoxReadOptions& options) {
  auto bad_line = [&](const std::string& msg, int64_t line) { return geom::bad_input(msg, FileLoc{name, line, -1}); };
  auto bad_byte = [&](const std::string& msg, size_t at) {
    return geom::bad_input(msg, FileLoc{name, 0, int64_t(at)});
  };
  // Text header: one keyword per line up to "data".
  size_t pos = 0;
  int64_t line_no = 0;
  bool have_dim = false, have_translate = false, have_scale = false, have_data = false;
  int64_t dims[3] = {0, 0, 0};
  VoxelGrid grid;
  while (pos < bytes.size() && !have_data) {
    size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string_view line(bytes.data() + pos, eol - pos);
    pos = eol < bytes.size() ? eol + 1 : eol;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::vector<std::string_view> t = split_ws(line);
    if (line_no == 1) {
      if (t.empty() || t[0] != "#binvox") return bad_line("not a binvox file (expected '#binvox 1')", 1);
      if (t.size() != 2 || t[1] != "1")
        return bad_line("unsupported binvox version line '" + std::string(line) + "' (expected '#binvox 1')", 1);
      continue;
    }
    if (t.empty() || t[0][0] == '#') continue;
    const std::string_view key = t[0];
    if (key == "dim") {
      if (have_dim) return bad_line("repeated 'dim' line", line_no);
      if (t.size() != 4) return bad_line("'dim' needs 3 integers", line_no);
      for (int a = 0; a < 3; ++a)
        if (!parse_int(t[size_t(a) + 1], dims[a]) || dims[a] < 1 || dims[a] > 65535)
          return bad_line("bad dimension '" + std::string(t[size_t(a) + 1]) + "' (1..65535)", line_no);
      have_dim = true;
    } else if (key == "translate") {
      if (have_translate) return bad_line("repeated 'translate' line", line_no);
      if (t.size() != 4) return bad_line("'translate' needs 3 numbers", line_no);
      for (int a = 0; a < 3; ++a)
        if (!parse_double(t[size_t(a) + 1], grid.translate[size_t(a)]))
          return bad_line("bad number '" + std::string(t[size_t(a) + 1]) + "' in 'translate'", line_no);
      have_translate = true;
    } else if (key == "scale") {
      if (have_scale) return bad_line("repeated 'scale' line", line_no);
      if (t.size() != 2 || !parse_double(t[1], grid.scale)) return bad_line("'scale' needs 1 number", line_no);
      have_scale = true;
    } else if (key == "data") {
      if (t.size() != 1) return bad_line("unexpected text after 'data'", line_no);
      have_data = true;
    } else {
      return bad_line("unknown binvox keyword '" + std::string(key) + "'", line_no);
    }
  }
  if (!have_data) return bad_line("no 'data' line: the header is truncated", line_no);
  if (!have_dim) return bad_line("no 'dim' line before 'data'", line_no);
  if (dims[0] != dims[1] || dims[1] != dims[2])
    return Status(Error::kUnsupported,
                  "non-cubic binvox dims " + std::to_string(dims[0]) + " " + std::to_string(dims[1]) + " " +
                      std::to_string(dims[2]) + " are not defined by binvox v1",
                  FileLoc{name, 0, -1});
  const uint64_t dim = uint64_t(dims[0]);
  const uint64_t total = dim * dim * dim;
  if (total > options.max_voxels)
    return Status(Error::kResourceLimit,
                  "binvox grid of " + std::to_string(total) + " voxels exceeds the limit of " +
                      std::to_string(options.max_voxels),
                  FileLoc{name});
  const size_t data_at = pos;
  // Each (value, count) pair covers at most 255 voxels: check before allocating.
  const uint64_t max_cover = uint64_t(bytes.size() - data_at) / 2 * 255;
  if (total > max_cover)
    return bad_byte("truncated: the grid of " + std::to_string(total) + " voxels needs more run-length data than the " +
                        std::to_string(bytes.size() - data_at) + " bytes after the header can hold",
                    data_at);
  std::array<int, 3> out_dims = {int(dim), int(dim), int(dim)};
  const bool crop = options.crop_to != std::array<int, 3>{0, 0, 0};
  if (crop) {
    for (int a = 0; a < 3; ++a)
      if (options.crop_to[size_t(a)] < 1 || uint64_t(options.crop_to[size_t(a)]) > dim)
        return Status(Error::kInvalidArgument,
                      "crop dims " + voxel_text(options.crop_to[0], options.crop_to[1], options.crop_to[2]) +
                          " must lie in 1.." + std::to_string(dim),
                      FileLoc{name});
    out_dims = options.crop_to;
  }
  const uint64_t nx = uint64_t(out_dims[0]), ny = uint64_t(out_dims[1]), nz = uint64_t(out_dims[2]);
  grid.dims = out_dims;
  grid.voxels.assign(size_t(nx * ny * nz), 0);

  uint64_t n = 0;  // binvox index of the next voxel
  size_t p = data_at;
  while (n < total) {
    if (bytes.size() - p < 2)
      return bad_byte(
          "truncated run-length data: " + std::to_string(n) + " of " + std::to_string(total) + " voxels decoded", p);
    const uint8_t value = uint8_t(bytes[p]), count = uint8_t(bytes[p + 1]);
    if (value > 1) return bad_byte("run value " + std::to_string(value) + " is neither 0 nor 1", p);
    if (count == 0) return bad_byte("run of length 0", p + 1);
    if (count > total - n)
      return bad_byte("run of " + std::to_string(count) + " voxels overflows the grid at voxel " + std::to_string(n) +
                          " of " + std::to_string(total),
                      p);
    if (value) {
      for (uint64_t m = n; m < n + count; ++m) {
        // m = x * dim² + z * dim + y; our (i, j, k) = (x, y, z).
        const uint64_t x = m / (dim * dim), z = (m / dim) % dim, y = m % dim;
        if (x >= nx || y >= ny || z >= nz)
          return bad_byte("voxel " + voxel_text(int(x), int(y), int(z)) + " is set, outside the requested " +
                              std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz) + " grid",
                          p);
        grid.voxels[size_t((x * ny + y) * nz + z)] = 1;
      }
    }
    n += count;
    p += 2;
  }
  if (p != bytes.size())
    return bad_byte(std::to_string(bytes.size() - p) + " unexpected bytes after the last voxel", p);
  return grid;
}

Result<VoxelGrid> read_binvox(const std::string& path, const BinvoxReadOptions& options) {
  return geom::decode_file(path, geom::kMaxFileBytes, decode_binvox, options);
}

}  // namespace vis
