// PLY and PCD point-cloud readers; see include/slung/map/readers.hpp. Written against the format
// descriptions (PLY: Turk's "The PLY polygon file format"; PCD: PCL's "The PCD file format" v0.7)
// and tested against files written by plyfile and pypcd4 (tests/unit/map/fixtures/).
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/map/readers.hpp"
#include "map_file.hpp"

namespace slung::map {
namespace {

using detail::fail;

std::string read_all(const std::string& path) {
  std::ifstream in = detail::open_map_file(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail(path, "error while reading the map file");
  return ss.str();
}

/// Scalar types of both formats: size and how to read one from bytes.
enum class Scalar { I8, U8, I16, U16, I32, U32, F32, F64 };
int size_of(Scalar s) {
  switch (s) {
    case Scalar::I8: case Scalar::U8: return 1;
    case Scalar::I16: case Scalar::U16: return 2;
    case Scalar::I32: case Scalar::U32: case Scalar::F32: return 4;
    case Scalar::F64: return 8;
  }
  return 0;
}

template <class T>
T load_as(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    std::reverse(b, b + sizeof(T));
    std::memcpy(&v, b, sizeof(T));
  }
  return v;
}

double load_scalar(Scalar s, const char* p, bool swap) {
  switch (s) {
    case Scalar::I8: return load_as<std::int8_t>(p, false);
    case Scalar::U8: return load_as<std::uint8_t>(p, false);
    case Scalar::I16: return load_as<std::int16_t>(p, swap);
    case Scalar::U16: return load_as<std::uint16_t>(p, swap);
    case Scalar::I32: return load_as<std::int32_t>(p, swap);
    case Scalar::U32: return load_as<std::uint32_t>(p, swap);
    case Scalar::F32: return load_as<float>(p, swap);
    case Scalar::F64: return load_as<double>(p, swap);
  }
  return 0.0;
}

/// Splits a header line into words (spaces and tabs).
std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

bool parse_count(std::string_view s, std::size_t& v) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

/// Reads lines from a buffer, counting them (1-based) for messages.
struct Lines {
  const std::string& text;
  std::size_t pos = 0;
  int line = 0;
  bool next(std::string_view& out) {
    if (pos >= text.size()) return false;
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    out = std::string_view(text).substr(pos, eol - pos);
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    pos = eol + 1;
    ++line;
    return true;
  }
};

/// Coordinates beyond this are refused (the scenario's own limit on numbers).
constexpr double kMaxCoordinate = 1e9;

void check_point(const std::string& path, const Vec3& p, std::size_t i, std::string_view what) {
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxCoordinate)
    fail(path, fmt::format("{} {}: coordinates [{}, {}, {}] must be finite and of magnitude <= {}", what, i, p.x(),
                           p.y(), p.z(), kMaxCoordinate));
}

// ---- PLY ----------------------------------------------------------------------------------------

bool ply_scalar(std::string_view t, Scalar& s) {
  static constexpr std::pair<std::string_view, Scalar> kNames[] = {
      {"char", Scalar::I8},    {"int8", Scalar::I8},     {"uchar", Scalar::U8},   {"uint8", Scalar::U8},
      {"short", Scalar::I16},  {"int16", Scalar::I16},   {"ushort", Scalar::U16}, {"uint16", Scalar::U16},
      {"int", Scalar::I32},    {"int32", Scalar::I32},   {"uint", Scalar::U32},   {"uint32", Scalar::U32},
      {"float", Scalar::F32},  {"float32", Scalar::F32}, {"double", Scalar::F64}, {"float64", Scalar::F64}};
  for (const auto& [name, v] : kNames)
    if (t == name) {
      s = v;
      return true;
    }
  return false;
}

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::F32;
  bool list = false;
  Scalar count_type = Scalar::U8;
};
struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> props;
};

}  // namespace

std::vector<Vec3> read_ply(const std::string& path) {
  const std::string text = read_all(path);
  Lines lines{text};
  std::string_view line;
  if (!lines.next(line) || line != "ply") fail(path, "not a PLY file (the first line must be 'ply')");
  enum class Fmt { Ascii, Little, Big } fmt_kind = Fmt::Ascii;
  bool have_format = false;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (lines.next(line)) {
    const auto w = words(line);
    if (w.empty()) continue;
    const std::string at = fmt::format("line {}", lines.line);
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3) fail(path, fmt::format("{}: expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'", at));
      if (w[1] == "ascii") fmt_kind = Fmt::Ascii;
      else if (w[1] == "binary_little_endian") fmt_kind = Fmt::Little;
      else if (w[1] == "binary_big_endian") fmt_kind = Fmt::Big;
      else fail(path, fmt::format("{}: unknown format '{}'", at, w[1]));
      if (w[2] != "1.0") fail(path, fmt::format("{}: unsupported PLY version '{}' (expected 1.0)", at, w[2]));
      have_format = true;
    } else if (w[0] == "element") {
      std::size_t n = 0;
      if (w.size() != 3 || !parse_count(w[2], n)) fail(path, fmt::format("{}: expected 'element <name> <count>'", at));
      elements.push_back({std::string(w[1]), n, {}});
    } else if (w[0] == "property") {
      if (elements.empty()) fail(path, fmt::format("{}: a property before any element", at));
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.list = true;
        if (!ply_scalar(w[2], p.count_type)) fail(path, fmt::format("{}: unknown property type '{}'", at, w[2]));
        if (!ply_scalar(w[3], p.type)) fail(path, fmt::format("{}: unknown property type '{}'", at, w[3]));
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        if (!ply_scalar(w[1], p.type)) fail(path, fmt::format("{}: unknown property type '{}'", at, w[1]));
        p.name = std::string(w[2]);
      } else {
        fail(path, fmt::format("{}: expected 'property <type> <name>' or 'property list <type> <type> <name>'", at));
      }
      elements.back().props.push_back(std::move(p));
    } else {
      fail(path, fmt::format("{}: unknown header keyword '{}'", at, w[0]));
    }
  }
  if (!ended) fail(path, "the header has no 'end_header' line");
  if (!have_format) fail(path, "the header has no 'format' line");
  const auto vit = std::find_if(elements.begin(), elements.end(), [](const PlyElement& e) { return e.name == "vertex"; });
  if (vit == elements.end()) fail(path, "no 'vertex' element");
  int ix[3] = {-1, -1, -1};
  for (int k = 0; k < static_cast<int>(vit->props.size()); ++k)
    for (int a = 0; a < 3; ++a)
      if (vit->props[k].name == std::string(1, "xyz"[a])) {
        if (vit->props[k].list) fail(path, fmt::format("vertex property '{}' is a list", vit->props[k].name));
        ix[a] = k;
      }
  for (int a = 0; a < 3; ++a)
    if (ix[a] < 0) fail(path, fmt::format("the vertex element has no property '{}'", "xyz"[a]));
  if (vit->count > text.size()) fail(path, fmt::format("{} vertices declared, more than the file can hold", vit->count));

  std::vector<Vec3> pts;
  pts.reserve(vit->count);
  if (fmt_kind == Fmt::Ascii) {
    std::vector<double> vals;
    for (auto e = elements.begin(); e != elements.end(); ++e) {
      const bool is_vertex = e == vit;
      for (std::size_t i = 0; i < e->count; ++i) {
        if (!lines.next(line))
          fail(path, fmt::format("the file ends in element '{}' {} of {} (truncated?)", e->name, i, e->count));
        const auto w = words(line);
        std::size_t k = 0;
        vals.clear();
        for (const PlyProperty& p : e->props) {
          std::size_t n = 1;
          if (p.list) {
            double c = 0.0;
            if (k >= w.size() || !parse_double(w[k], c) || c < 0 || c != std::floor(c))
              fail(path, fmt::format("line {}: expected a list count for '{}'", lines.line, p.name));
            n = static_cast<std::size_t>(c);
            ++k;
          }
          for (std::size_t m = 0; m < n; ++m, ++k) {
            double v = 0.0;
            if (k >= w.size()) fail(path, fmt::format("line {}: expected {} values, got {}", lines.line, e->props.size(), w.size()));
            if (!parse_double(w[k], v)) fail(path, fmt::format("line {}: '{}' is not a number", lines.line, w[k]));
            if (!p.list) vals.push_back(v);
          }
          if (p.list) vals.push_back(0.0);
        }
        if (k != w.size())
          fail(path, fmt::format("line {}: {} values, expected {}", lines.line, w.size(), k));
        if (is_vertex) {
          const Vec3 p(vals[ix[0]], vals[ix[1]], vals[ix[2]]);
          check_point(path, p, i, "vertex");
          pts.push_back(p);
        }
      }
      if (is_vertex) break;  // later elements (faces) are not needed
    }
    return pts;
  }
  const bool swap = (fmt_kind == Fmt::Big) != (std::endian::native == std::endian::big);
  std::size_t pos = lines.pos;
  auto need = [&](std::size_t n, const PlyElement& e, std::size_t i) {
    if (pos + n > text.size())
      fail(path, fmt::format("the file ends in element '{}' {} of {} (truncated?)", e.name, i, e.count));
  };
  for (auto e = elements.begin(); e != elements.end(); ++e) {
    const bool is_vertex = e == vit;
    // Fixed-size records (no lists): one stride per element.
    const bool fixed = std::none_of(e->props.begin(), e->props.end(), [](const PlyProperty& p) { return p.list; });
    std::vector<std::size_t> offset(e->props.size());
    std::size_t stride = 0;
    for (std::size_t k = 0; k < e->props.size(); ++k) {
      offset[k] = stride;
      stride += static_cast<std::size_t>(size_of(e->props[k].type));
    }
    for (std::size_t i = 0; i < e->count; ++i) {
      if (fixed) {
        need(stride, *e, i);
        if (is_vertex) {
          const char* r = text.data() + pos;
          Vec3 p;
          for (int a = 0; a < 3; ++a) p(a) = load_scalar(e->props[ix[a]].type, r + offset[ix[a]], swap);
          check_point(path, p, i, "vertex");
          pts.push_back(p);
        }
        pos += stride;
        continue;
      }
      Vec3 p = Vec3::Zero();
      for (std::size_t k = 0; k < e->props.size(); ++k) {
        const PlyProperty& pr = e->props[k];
        std::size_t n = 1;
        if (pr.list) {
          need(static_cast<std::size_t>(size_of(pr.count_type)), *e, i);
          const double c = load_scalar(pr.count_type, text.data() + pos, swap);
          if (c < 0) fail(path, fmt::format("element '{}' {}: negative list count", e->name, i));
          n = static_cast<std::size_t>(c);
          pos += static_cast<std::size_t>(size_of(pr.count_type));
        }
        const std::size_t bytes = n * static_cast<std::size_t>(size_of(pr.type));
        need(bytes, *e, i);
        if (is_vertex && !pr.list)
          for (int a = 0; a < 3; ++a)
            if (ix[a] == static_cast<int>(k)) p(a) = load_scalar(pr.type, text.data() + pos, swap);
        pos += bytes;
      }
      if (is_vertex) {
        check_point(path, p, i, "vertex");
        pts.push_back(p);
      }
    }
    if (is_vertex) break;
  }
  return pts;
}

// ---- PCD ----------------------------------------------------------------------------------------

std::vector<Vec3> read_pcd(const std::string& path) {
  const std::string text = read_all(path);
  Lines lines{text};
  std::string_view line;
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  std::size_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::string data;
  while (lines.next(line)) {
    const auto w = words(line);
    if (w.empty() || w[0][0] == '#') continue;
    const std::string at = fmt::format("line {}", lines.line);
    const std::string_view key = w[0];
    auto ints = [&](std::vector<int>& out) {
      for (std::size_t k = 1; k < w.size(); ++k) {
        std::size_t v = 0;
        if (!parse_count(w[k], v) || v == 0 || v > 1u << 20) fail(path, fmt::format("{}: {}: '{}' is not a positive integer", at, key, w[k]));
        out.push_back(static_cast<int>(v));
      }
    };
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      for (std::size_t k = 1; k < w.size(); ++k) fields.emplace_back(w[k]);
    } else if (key == "SIZE") {
      ints(sizes);
    } else if (key == "COUNT") {
      ints(counts);
    } else if (key == "TYPE") {
      for (std::size_t k = 1; k < w.size(); ++k) {
        if (w[k].size() != 1 || std::string_view("IUF").find(w[k][0]) == std::string_view::npos)
          fail(path, fmt::format("{}: TYPE: '{}' is not I, U or F", at, w[k]));
        types.push_back(w[k][0]);
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::size_t v = 0;
      if (w.size() != 2 || !parse_count(w[1], v)) fail(path, fmt::format("{}: {}: expected one integer", at, key));
      if (key == "WIDTH") width = v, have_width = true;
      else if (key == "HEIGHT") height = v;
      else points = v, have_points = true;
    } else if (key == "DATA") {
      if (w.size() != 2) fail(path, fmt::format("{}: expected 'DATA ascii' or 'DATA binary'", at));
      data = std::string(w[1]);
      break;
    } else {
      fail(path, fmt::format("{}: unknown header keyword '{}'", at, key));
    }
  }
  if (data.empty()) fail(path, "not a PCD file, or its header has no DATA line");
  if (data == "binary_compressed")
    fail(path, "DATA binary_compressed is not supported (save it as ascii or binary, e.g. pcl_convert_pcd_ascii_binary)");
  if (data != "ascii" && data != "binary") fail(path, fmt::format("unknown DATA '{}' (expected ascii or binary)", data));
  if (fields.empty()) fail(path, "the header has no FIELDS line");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    fail(path, fmt::format("FIELDS has {} entries but SIZE {}, TYPE {}, COUNT {}", fields.size(), sizes.size(), types.size(),
                           counts.size()));
  if (!have_points) {
    if (!have_width) fail(path, "the header has neither POINTS nor WIDTH");
    points = width * height;
  }
  if (have_width && width * height != points)
    fail(path, fmt::format("WIDTH x HEIGHT = {} x {} differs from POINTS {}", width, height, points));
  std::vector<Scalar> sc(fields.size());
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const int s = sizes[k];
    const char t = types[k];
    if (t == 'F' && s == 4) sc[k] = Scalar::F32;
    else if (t == 'F' && s == 8) sc[k] = Scalar::F64;
    else if (t == 'I' && (s == 1 || s == 2 || s == 4)) sc[k] = s == 1 ? Scalar::I8 : s == 2 ? Scalar::I16 : Scalar::I32;
    else if (t == 'U' && (s == 1 || s == 2 || s == 4)) sc[k] = s == 1 ? Scalar::U8 : s == 2 ? Scalar::U16 : Scalar::U32;
    else fail(path, fmt::format("field '{}': unsupported TYPE {} with SIZE {}", fields[k], t, s));
  }
  int ix[3] = {-1, -1, -1};
  std::vector<std::size_t> col(fields.size()), off(fields.size());
  std::size_t ncol = 0, stride = 0;
  for (std::size_t k = 0; k < fields.size(); ++k) {
    col[k] = ncol;
    off[k] = stride;
    ncol += static_cast<std::size_t>(counts[k]);
    stride += static_cast<std::size_t>(counts[k]) * static_cast<std::size_t>(sizes[k]);
    for (int a = 0; a < 3; ++a)
      if (fields[k] == std::string(1, "xyz"[a])) {
        if (counts[k] != 1) fail(path, fmt::format("field '{}' has COUNT {} (expected 1)", fields[k], counts[k]));
        ix[a] = static_cast<int>(k);
      }
  }
  for (int a = 0; a < 3; ++a)
    if (ix[a] < 0) fail(path, fmt::format("FIELDS has no '{}'", "xyz"[a]));
  if (points > text.size()) fail(path, fmt::format("{} points declared, more than the file can hold", points));
  std::vector<Vec3> pts;
  pts.reserve(points);
  if (data == "ascii") {
    for (std::size_t i = 0; i < points; ++i) {
      if (!lines.next(line)) fail(path, fmt::format("the file ends at point {} of {} (truncated?)", i, points));
      const auto w = words(line);
      if (w.size() != ncol) fail(path, fmt::format("line {}: {} values, expected {}", lines.line, w.size(), ncol));
      Vec3 p;
      for (int a = 0; a < 3; ++a) {
        const auto& s = w[col[ix[a]]];
        if (s == "nan" || s == "NaN" || s == "-nan") {
          p(a) = std::nan("");
        } else if (!parse_double(s, p(a))) {
          fail(path, fmt::format("line {}: '{}' is not a number", lines.line, s));
        }
      }
      if (std::isnan(p.x()) || std::isnan(p.y()) || std::isnan(p.z())) continue;  // invalid point of an organized cloud
      check_point(path, p, i, "point");
      pts.push_back(p);
    }
    return pts;
  }
  const std::size_t start = lines.pos;
  if (start + points * stride > text.size())
    fail(path, fmt::format("{} points of {} bytes need {} bytes of data, the file has {} (truncated?)", points, stride,
                           points * stride, text.size() - std::min(start, text.size())));
  const bool swap = std::endian::native == std::endian::big;  // PCD binary data is little-endian
  for (std::size_t i = 0; i < points; ++i) {
    const char* r = text.data() + start + i * stride;
    Vec3 p;
    for (int a = 0; a < 3; ++a) p(a) = load_scalar(sc[ix[a]], r + off[ix[a]], swap);
    if (std::isnan(p.x()) || std::isnan(p.y()) || std::isnan(p.z())) continue;
    check_point(path, p, i, "point");
    pts.push_back(p);
  }
  return pts;
}

}  // namespace slung::map
