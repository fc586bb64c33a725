// NumPy .npy arrays (format 1.0 written; 1.0, 2.0 and 3.0 read), after the
// format description of NEP 1 / numpy.lib.format.
#include <bit>
#include <cctype>
#include <cstring>
#include <limits>

#include "geom/file_util.h"
#include "vis/image_io.h"

namespace vis {

using geom::Error;
using geom::FileLoc;
using geom::Result;
using geom::Status;

uint64_t NpyArray::element_count() const {
  uint64_t n = 1;
  for (uint64_t d : shape) n *= d;
  return n;
}

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicLen = 6;

template <class T>
T byteswap_value(T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// prod(shape) * item, or false on overflow.
bool checked_size(std::span<const uint64_t> shape, uint64_t item, uint64_t& out) {
  uint64_t n = item;
  for (uint64_t d : shape)
    if (__builtin_mul_overflow(n, d, &n)) return false;
  out = n;
  return true;
}

std::string shape_text(std::span<const uint64_t> shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

// A strict parser for the Python dict literal of a .npy header:
// {'descr': '<u4', 'fortran_order': False, 'shape': (3, 4), }
class HeaderParser {
 public:
  HeaderParser(std::string_view bytes, size_t begin, size_t end, const std::string& name)
      : b_(bytes), pos_(begin), end_(end), name_(name) {}

  Status parse(std::string& descr, bool& fortran, std::vector<uint64_t>& shape) {
    bool have_descr = false, have_fortran = false, have_shape = false;
    skip_ws();
    if (!eat('{')) return error("header does not start with '{'");
    for (;;) {
      skip_ws();
      if (eat('}')) break;
      size_t key_at = pos_;
      std::string key;
      VISCELL_RETURN_IF_ERROR(parse_string(key));
      skip_ws();
      if (!eat(':')) return error("expected ':' after key '" + key + "'");
      skip_ws();
      if (key == "descr") {
        if (have_descr) return error_at("repeated key 'descr'", key_at);
        if (pos_ < end_ && b_[pos_] == '[') return error("unsupported dtype: structured arrays are not supported");
        VISCELL_RETURN_IF_ERROR(parse_string(descr));
        have_descr = true;
      } else if (key == "fortran_order") {
        if (have_fortran) return error_at("repeated key 'fortran_order'", key_at);
        if (eat_word("True")) fortran = true;
        else if (eat_word("False")) fortran = false;
        else return error("'fortran_order' must be True or False");
        have_fortran = true;
      } else if (key == "shape") {
        if (have_shape) return error_at("repeated key 'shape'", key_at);
        VISCELL_RETURN_IF_ERROR(parse_shape(shape));
        have_shape = true;
      } else {
        return error_at("unexpected key '" + key + "' (a .npy header has exactly 'descr', 'fortran_order', 'shape')",
                        key_at);
      }
      skip_ws();
      if (eat(',')) continue;
      skip_ws();
      if (eat('}')) break;
      return error("expected ',' or '}' in the header dictionary");
    }
    skip_ws();
    if (pos_ != end_) return error("unexpected characters after the header dictionary");
    if (!have_descr) return error("header has no 'descr' key");
    if (!have_fortran) return error("header has no 'fortran_order' key");
    if (!have_shape) return error("header has no 'shape' key");
    return Status::ok();
  }

  Status error(const std::string& msg) const { return error_at(msg, pos_); }
  Status error_at(const std::string& msg, size_t at) const {
    return geom::bad_input(msg, FileLoc{name_, 0, int64_t(at)});
  }

 private:
  void skip_ws() {
    while (pos_ < end_ && (b_[pos_] == ' ' || b_[pos_] == '\t' || b_[pos_] == '\n' || b_[pos_] == '\r')) ++pos_;
  }
  bool eat(char c) {
    if (pos_ < end_ && b_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool eat_word(std::string_view w) {
    if (end_ - pos_ < w.size() || b_.compare(pos_, w.size(), w) != 0) return false;
    size_t after = pos_ + w.size();
    if (after < end_ && (std::isalnum(static_cast<unsigned char>(b_[after])) || b_[after] == '_')) return false;
    pos_ = after;
    return true;
  }
  Status parse_string(std::string& out) {
    if (pos_ >= end_ || (b_[pos_] != '\'' && b_[pos_] != '"')) return error("expected a quoted string");
    const char q = b_[pos_++];
    size_t start = pos_;
    while (pos_ < end_ && b_[pos_] != q) {
      if (b_[pos_] == '\\') return error("escapes in header strings are not supported");
      ++pos_;
    }
    if (pos_ >= end_) return error_at("unterminated string", start - 1);
    out.assign(b_, start, pos_ - start);
    ++pos_;
    return Status::ok();
  }
  Status parse_shape(std::vector<uint64_t>& shape) {
    if (!eat('(')) return error("'shape' must be a tuple");
    shape.clear();
    bool trailing_comma = false;
    for (;;) {
      skip_ws();
      if (eat(')')) break;
      size_t at = pos_;
      if (pos_ >= end_ || !std::isdigit(static_cast<unsigned char>(b_[pos_])))
        return error("expected a non-negative integer in 'shape'");
      uint64_t v = 0;
      while (pos_ < end_ && std::isdigit(static_cast<unsigned char>(b_[pos_]))) {
        if (__builtin_mul_overflow(v, 10, &v) || __builtin_add_overflow(v, uint64_t(b_[pos_] - '0'), &v))
          return error_at("dimension in 'shape' is too large", at);
        ++pos_;
      }
      if (shape.size() == 64) return error_at("more than 64 dimensions", at);
      shape.push_back(v);
      skip_ws();
      trailing_comma = eat(',');
      if (trailing_comma) continue;
      skip_ws();
      if (eat(')')) break;
      return error("expected ',' or ')' in 'shape'");
    }
    // Python's (5) is an int, not a tuple: a 1-tuple needs its comma.
    if (shape.size() == 1 && !trailing_comma) return error("'shape' (n) must be written (n,)");
    return Status::ok();
  }

  std::string_view b_;
  size_t pos_, end_;
  const std::string& name_;
};

struct DTypeInfo {
  NpyDType dtype;
  bool big_endian;
  bool is_bool;
  size_t item;
};

bool parse_descr(const std::string& d, DTypeInfo& out) {
  if (d.size() != 3) return false;
  const char order = d[0];
  if (order != '<' && order != '>' && order != '|' && order != '=') return false;
  const std::string t = d.substr(1);
  if (t == "u1" || t == "b1") {
    out = {NpyDType::kUint8, false, t == "b1", 1};
    return true;
  }
  if (order == '|') return false;  // multi-byte types need a byte order
  const bool be = order == '>';
  if (t == "u4") out = {NpyDType::kUint32, be, false, 4};
  else if (t == "u8") out = {NpyDType::kUint64, be, false, 8};
  else if (t == "f4") out = {NpyDType::kFloat32, be, false, 4};
  else if (t == "f8") out = {NpyDType::kFloat64, be, false, 8};
  else return false;
  return true;
}

template <class T>
std::vector<T> load_values(const char* src, size_t count, bool file_big_endian) {
  std::vector<T> v(count);
  if (count) std::memcpy(v.data(), src, count * sizeof(T));
  if (sizeof(T) > 1 && file_big_endian != (std::endian::native == std::endian::big))
    for (T& x : v) x = byteswap_value(x);
  return v;
}

template <class T>
constexpr const char* descr_of() {
  if constexpr (std::same_as<T, uint8_t>) return "|u1";
  else if constexpr (std::same_as<T, uint32_t>) return "<u4";
  else if constexpr (std::same_as<T, uint64_t>) return "<u8";
  else if constexpr (std::same_as<T, float>) return "<f4";
  else return "<f8";
}

}  // namespace

std::string encode_npy_header(std::string_view descr, std::span<const uint64_t> shape) {
  std::string dict =
      "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': " + shape_text(shape) + ", }";
  // Pad with spaces and end with '\n' so that the data starts at a multiple of 64.
  int version = 1;
  size_t prefix = kMagicLen + 2 + 2;
  size_t total = (prefix + dict.size() + 1 + 63) / 64 * 64;
  if (total - prefix > 65535) {
    version = 2;
    prefix = kMagicLen + 2 + 4;
    total = (prefix + dict.size() + 1 + 63) / 64 * 64;
  }
  const size_t hlen = total - prefix;
  std::string out;
  out.reserve(total);
  out.append(kMagic, kMagicLen);
  out += char(version);
  out += char(0);
  out += char(hlen & 0xff);
  out += char((hlen >> 8) & 0xff);
  if (version == 2) {
    out += char((hlen >> 16) & 0xff);
    out += char((hlen >> 24) & 0xff);
  }
  out += dict;
  out.append(total - out.size() - 1, ' ');
  out += '\n';
  return out;
}

namespace {

template <class T>
Result<std::string> encode_impl(std::span<const uint64_t> shape, std::span<const T> values, bool as_bool) {
  uint64_t count = 0, bytes = 0;
  if (!checked_size(shape, 1, count) || !checked_size(shape, sizeof(T), bytes))
    return Status(Error::kInvalidArgument, "array shape " + shape_text(shape) + " overflows");
  if (values.size() != count)
    return Status(Error::kInvalidArgument, "array of shape " + shape_text(shape) + " needs " + std::to_string(count) +
                                               " values, got " + std::to_string(values.size()));
  if constexpr (std::same_as<T, uint8_t>) {
    if (as_bool)
      for (size_t i = 0; i < values.size(); ++i)
        if (values[i] > 1)
          return Status(Error::kInvalidArgument,
                        "bool array holds " + std::to_string(values[i]) + " at element " + std::to_string(i));
  }
  std::string out = encode_npy_header(as_bool ? "|b1" : descr_of<T>(), shape);
  out.reserve(out.size() + size_t(bytes));
  const size_t data_at = out.size();
  out.resize(data_at + size_t(bytes));
  if (bytes) std::memcpy(out.data() + data_at, values.data(), size_t(bytes));
  if constexpr (sizeof(T) > 1) {
    if (std::endian::native == std::endian::big) {
      for (size_t i = 0; i < values.size(); ++i) {
        T v = byteswap_value(values[i]);
        std::memcpy(out.data() + data_at + i * sizeof(T), &v, sizeof(T));
      }
    }
  }
  return out;
}

}  // namespace

Result<NpyArray> decode_npy(std::string_view bytes, const std::string& name) {
  auto bad = [&](const std::string& msg, size_t at) { return geom::bad_input(msg, FileLoc{name, 0, int64_t(at)}); };
  if (bytes.size() < kMagicLen || bytes.compare(0, kMagicLen, kMagic, kMagicLen) != 0)
    return bad("not a .npy file (bad magic; expected \\x93NUMPY)", 0);
  if (bytes.size() < kMagicLen + 2) return bad("truncated .npy file: no format version", bytes.size());
  const unsigned major = uint8_t(bytes[6]), minor = uint8_t(bytes[7]);
  if (major < 1 || major > 3 || minor != 0)
    return bad("unsupported .npy format version " + std::to_string(major) + "." + std::to_string(minor), 6);
  const size_t len_bytes = major == 1 ? 2 : 4;
  const size_t header_at = 8 + len_bytes;
  if (bytes.size() < header_at) return bad("truncated .npy file: no header length", bytes.size());
  uint64_t hlen = 0;
  for (size_t i = 0; i < len_bytes; ++i) hlen |= uint64_t(uint8_t(bytes[8 + i])) << (8 * i);
  if (hlen > bytes.size() - header_at)
    return bad("header length " + std::to_string(hlen) + " runs past the end of the file (" +
                   std::to_string(bytes.size()) + " bytes)",
               8);
  const size_t data_at = header_at + size_t(hlen);

  std::string descr;
  bool fortran = false;
  std::vector<uint64_t> shape;
  HeaderParser parser(bytes, header_at, data_at, name);
  VISCELL_RETURN_IF_ERROR(parser.parse(descr, fortran, shape));
  DTypeInfo dt{};
  if (!parse_descr(descr, dt))
    return bad("unsupported dtype '" + descr + "' (supported: |u1 |b1 <u4 <u8 <f4 <f8 and >u4 >u8 >f4 >f8)", header_at);
  if (fortran) return bad("fortran order not supported (save the array in C order)", header_at);
  uint64_t need = 0;
  if (!checked_size(shape, dt.item, need))
    return bad("shape " + shape_text(shape) + " overflows 64-bit sizes", header_at);
  const uint64_t have = bytes.size() - data_at;
  if (need != have)
    return bad("shape " + shape_text(shape) + " of dtype '" + descr + "' needs " + std::to_string(need) +
                   " bytes of data, but the file has " + std::to_string(have) + " bytes after the header",
               data_at);

  NpyArray out;
  out.shape = std::move(shape);
  out.is_bool = dt.is_bool;
  const size_t count = size_t(need / dt.item);
  const char* src = bytes.data() + data_at;
  switch (dt.dtype) {
    case NpyDType::kUint8: {
      std::vector<uint8_t> v = load_values<uint8_t>(src, count, false);
      if (dt.is_bool)
        for (size_t i = 0; i < count; ++i)
          if (v[i] > 1) return bad("bool element holds " + std::to_string(v[i]), data_at + i);
      out.values = std::move(v);
      break;
    }
    case NpyDType::kUint32: out.values = load_values<uint32_t>(src, count, dt.big_endian); break;
    case NpyDType::kUint64: out.values = load_values<uint64_t>(src, count, dt.big_endian); break;
    case NpyDType::kFloat32: out.values = load_values<float>(src, count, dt.big_endian); break;
    case NpyDType::kFloat64: out.values = load_values<double>(src, count, dt.big_endian); break;
  }
  return out;
}

Result<NpyArray> read_npy(const std::string& path, const NpyReadOptions& options) {
  return geom::decode_file(path, options.max_bytes, decode_npy);
}

template <NpyScalar T>
Result<std::string> encode_npy(std::span<const uint64_t> shape, std::span<const T> values) {
  return encode_impl<T>(shape, values, false);
}

Result<std::string> encode_npy(const NpyArray& array) {
  return std::visit(
      [&](const auto& v) -> Result<std::string> {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if (array.is_bool && !std::same_as<T, uint8_t>)
          return Status(Error::kInvalidArgument, "a bool .npy array must hold uint8 values");
        return encode_impl<T>(array.shape, std::span<const T>(v), array.is_bool);
      },
      array.values);
}

template <NpyScalar T>
Status write_npy(const std::string& path, std::span<const uint64_t> shape, std::span<const T> values) {
  Result<std::string> bytes = encode_npy<T>(shape, values);
  if (!bytes) return Status(bytes.status().error(), bytes.status().message(), FileLoc{path});
  return geom::write_file_atomic(path, *bytes);
}

Status write_npy(const std::string& path, const NpyArray& array) {
  Result<std::string> bytes = encode_npy(array);
  if (!bytes) return Status(bytes.status().error(), bytes.status().message(), FileLoc{path});
  return geom::write_file_atomic(path, *bytes);
}

#define VIS_NPY_INSTANTIATE(T)                                                               \
  template Result<std::string> encode_npy<T>(std::span<const uint64_t>, std::span<const T>); \
  template Status write_npy<T>(const std::string&, std::span<const uint64_t>, std::span<const T>);
VIS_NPY_INSTANTIATE(uint8_t)
VIS_NPY_INSTANTIATE(uint32_t)
VIS_NPY_INSTANTIATE(uint64_t)
VIS_NPY_INSTANTIATE(float)
VIS_NPY_INSTANTIATE(double)
#undef VIS_NPY_INSTANTIATE

}  // namespace vis
