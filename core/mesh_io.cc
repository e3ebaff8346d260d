// PLY / OFF / OBJ readers and writers (see mesh_io.h for the contract).
//
// Formats, as implemented here:
//  - PLY: Greg Turk's polygon file format (Stanford, 1994); header of `element`
//    and `property` lines, then ASCII lines or packed binary records.
//  - OFF: Geomview's Object File Format, `[ST][C][N]OFF` header keyword, counts
//    line, vertex lines, face lines `n i0 .. i(n-1) [colour]`; `#` comments.
//  - OBJ: Wavefront's polygonal subset (v, vn, f; other statements skipped).
// Numbers are parsed with std::from_chars and written with std::to_chars
// (shortest representation that parses back to the identical double), so text
// round trips are bit-exact as well as binary ones.
#include "core/mesh_io.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <istream>
#include <iterator>
#include <limits>
#include <new>
#include <ostream>
#include <type_traits>

namespace hullcast {
namespace {

// ---------------------------------------------------------------- text utilities

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Whitespace-separated tokens of one line.
class Tokens {
 public:
  Tokens() = default;
  explicit Tokens(std::string_view s) : s_(s) {}
  bool Next(std::string_view* tok) {
    SkipBlanks();
    if (pos_ >= s_.size()) return false;
    const size_t begin = pos_;
    while (pos_ < s_.size() && !IsBlank(s_[pos_])) ++pos_;
    *tok = s_.substr(begin, pos_ - begin);
    return true;
  }
  bool AtEnd() {
    SkipBlanks();
    return pos_ >= s_.size();
  }
  // Number of tokens left (does not consume them).
  size_t Remaining() const {
    Tokens copy = *this;
    size_t n = 0;
    std::string_view t;
    while (copy.Next(&t)) ++n;
    return n;
  }

 private:
  void SkipBlanks() {
    while (pos_ < s_.size() && IsBlank(s_[pos_])) ++pos_;
  }
  std::string_view s_;
  size_t pos_ = 0;
};

// Lines of a buffer, without their '\n'; numbered from 1.
class Lines {
 public:
  explicit Lines(std::string_view d) : d_(d) {}
  bool Next(std::string_view* line) {
    if (pos_ >= d_.size()) return false;
    size_t end = d_.find('\n', pos_);
    if (end == std::string_view::npos) end = d_.size();
    *line = d_.substr(pos_, end - pos_);
    pos_ = std::min(end + 1, d_.size());
    ++number_;
    return true;
  }
  size_t number() const { return number_; }  // of the line last returned
  size_t offset() const { return pos_; }      // of the next line

 private:
  std::string_view d_;
  size_t pos_ = 0;
  size_t number_ = 0;
};

// A token for an error message: at most 32 characters, non-printables escaped.
std::string Quote(std::string_view tok) {
  std::string out = "'";
  for (size_t i = 0; i < tok.size() && i < 32; ++i) {
    const unsigned char c = static_cast<unsigned char>(tok[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  if (tok.size() > 32) out += "...";
  return out + "'";
}

bool ParseDouble(std::string_view tok, double* out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), *out);
  return ec == std::errc() && p == tok.data() + tok.size();
}

bool ParseInt(std::string_view tok, int64_t* out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), *out);
  return ec == std::errc() && p == tok.data() + tok.size();
}

void AppendDouble(std::string& out, double v) {
  char buf[40];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, p);
}

void AppendInt(std::string& out, int64_t v) {
  char buf[24];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, p);
}

std::string Str(std::string_view s) { return std::string(s); }

uint8_t ColorFromUnit(double v) {
  if (!(v > 0.0)) return 0;  // also NaN
  if (v >= 1.0) return 255;
  return static_cast<uint8_t>(std::lround(v * 255.0));
}

// Checks the mesh before writing: attribute sizes and face indices.
Status CheckWritable(const TriangleMesh& mesh) {
  if (!mesh.IsConsistent()) {
    return InvalidArgumentError(
        "mesh is not consistent (an attribute array has the wrong size or a face index is out of range)");
  }
  return Status::Ok();
}

// Face corners of a polygon, fan-triangulated into `mesh`.
void AddFan(TriangleMesh& mesh, const std::vector<uint32_t>& corners) {
  for (size_t k = 1; k + 1 < corners.size(); ++k) {
    mesh.faces.push_back({VertexId(corners[0]), VertexId(corners[k]), VertexId(corners[k + 1])});
  }
}

// Reading never lets an allocation failure escape: a corrupt count that slips
// past the size checks must still come back as a Status.
template <typename Fn>
Result<TriangleMesh> Guarded(std::string_view name, Fn&& fn) {
  try {
    return fn();
  } catch (const std::bad_alloc&) {
    return InvalidArgumentError(Str(name) + ": out of memory while reading (corrupt counts?)");
  } catch (const std::length_error&) {
    return InvalidArgumentError(Str(name) + ": data too large while reading (corrupt counts?)");
  }
}

// ---------------------------------------------------------------- files

Result<std::string> ReadFileBytes(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    const int err = errno;
    if (err == ENOENT) return NotFoundError(path + ": no such file");
    return IoError(path + ": cannot open: " + std::strerror(err));
  }
  std::string data;
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) data.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) return IoError(path + ": read failed");
  return data;
}

// Writes to a temporary file beside `path` and renames it into place, so a
// reader never sees a half-written mesh.
Status WriteFileBytes(const std::string& path, const std::string& data) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return IoError(path + ": cannot open for writing: " + std::strerror(errno));
  const bool wrote = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) {
    std::remove(tmp.c_str());
    return IoError(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    return IoError(path + ": cannot rename temporary file: " + std::strerror(err));
  }
  return Status::Ok();
}

std::string LowerExtension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

Result<std::string> SlurpStream(std::istream& in, std::string_view name) {
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return IoError(Str(name) + ": read failed");
  return data;
}

Status PutStream(std::ostream& out, const Result<std::string>& encoded) {
  if (!encoded.ok()) return encoded.status();
  out.write(encoded->data(), static_cast<std::streamsize>(encoded->size()));
  if (!out) return IoError("stream write failed");
  return Status::Ok();
}

// ---------------------------------------------------------------- PLY

enum class PlyType : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(std::string_view s, PlyType* t) {
  if (s == "char" || s == "int8") *t = PlyType::kInt8;
  else if (s == "uchar" || s == "uint8") *t = PlyType::kUint8;
  else if (s == "short" || s == "int16") *t = PlyType::kInt16;
  else if (s == "ushort" || s == "uint16") *t = PlyType::kUint16;
  else if (s == "int" || s == "int32") *t = PlyType::kInt32;
  else if (s == "uint" || s == "uint32") *t = PlyType::kUint32;
  else if (s == "float" || s == "float32") *t = PlyType::kFloat32;
  else if (s == "double" || s == "float64") *t = PlyType::kFloat64;
  else return false;
  return true;
}

size_t PlySize(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 1;
}

bool IsIntegerType(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

void IntRange(PlyType t, int64_t* lo, int64_t* hi) {
  switch (t) {
    case PlyType::kInt8: *lo = INT8_MIN; *hi = INT8_MAX; return;
    case PlyType::kUint8: *lo = 0; *hi = UINT8_MAX; return;
    case PlyType::kInt16: *lo = INT16_MIN; *hi = INT16_MAX; return;
    case PlyType::kUint16: *lo = 0; *hi = UINT16_MAX; return;
    case PlyType::kInt32: *lo = INT32_MIN; *hi = INT32_MAX; return;
    case PlyType::kUint32: *lo = 0; *hi = UINT32_MAX; return;
    default: *lo = 0; *hi = 0; return;
  }
}

enum class Role : uint8_t { kSkip, kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kIntAttr, kFaceIndices };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kUint8;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  Role role = Role::kSkip;
  std::vector<int32_t>* attr = nullptr;  // for kIntAttr
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
};

enum class PlyEncoding { kAscii, kBinaryLittle, kBinaryBig };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;
  size_t header_lines = 0;
};

std::string_view TrimLine(std::string_view line) {
  while (!line.empty() && IsBlank(line.back())) line.remove_suffix(1);
  return line;
}

Status ParsePlyHeader(std::string_view data, std::string_view name, PlyHeader* h) {
  Lines lines(data);
  std::string_view line;
  const auto at = [&](size_t n) { return Str(name) + ": header line " + std::to_string(n) + ": "; };
  if (!lines.Next(&line) || TrimLine(line) != "ply") {
    return InvalidArgumentError(Str(name) + ": not a PLY file (the first line must be 'ply')");
  }
  bool have_format = false;
  while (true) {
    if (!lines.Next(&line)) return InvalidArgumentError(Str(name) + ": bad header: no 'end_header' line");
    Tokens tok(line);
    std::string_view kw;
    if (!tok.Next(&kw)) continue;  // tolerate blank header lines
    if (kw == "end_header") {
      if (!tok.AtEnd()) return InvalidArgumentError(at(lines.number()) + "unexpected text after 'end_header'");
      break;
    }
    if (kw == "comment" || kw == "obj_info") continue;
    if (kw == "format") {
      std::string_view fmt, version;
      if (have_format) return InvalidArgumentError(at(lines.number()) + "second 'format' line");
      if (!tok.Next(&fmt) || !tok.Next(&version) || !tok.AtEnd()) {
        return InvalidArgumentError(at(lines.number()) + "expected 'format <encoding> 1.0'");
      }
      if (fmt == "ascii") h->encoding = PlyEncoding::kAscii;
      else if (fmt == "binary_little_endian") h->encoding = PlyEncoding::kBinaryLittle;
      else if (fmt == "binary_big_endian") h->encoding = PlyEncoding::kBinaryBig;
      else return InvalidArgumentError(at(lines.number()) + "unknown format " + Quote(fmt));
      if (version != "1.0") return InvalidArgumentError(at(lines.number()) + "unsupported version " + Quote(version));
      have_format = true;
      continue;
    }
    if (kw == "element") {
      std::string_view ename, count;
      int64_t n = 0;
      if (!tok.Next(&ename) || !tok.Next(&count) || !tok.AtEnd()) {
        return InvalidArgumentError(at(lines.number()) + "expected 'element <name> <count>'");
      }
      if (!ParseInt(count, &n) || n < 0) {
        return InvalidArgumentError(at(lines.number()) + "bad element count " + Quote(count));
      }
      for (const PlyElement& e : h->elements) {
        if (e.name == ename) return InvalidArgumentError(at(lines.number()) + "duplicate element " + Quote(ename));
      }
      h->elements.push_back({Str(ename), static_cast<uint64_t>(n), {}});
      continue;
    }
    if (kw == "property") {
      if (h->elements.empty()) return InvalidArgumentError(at(lines.number()) + "'property' before any 'element'");
      PlyProperty p;
      std::string_view t1, t2, t3;
      if (!tok.Next(&t1)) return InvalidArgumentError(at(lines.number()) + "expected a property type");
      if (t1 == "list") {
        if (!tok.Next(&t2) || !tok.Next(&t3)) {
          return InvalidArgumentError(at(lines.number()) + "expected 'property list <count type> <type> <name>'");
        }
        if (!ParsePlyType(t2, &p.count_type) || !IsIntegerType(p.count_type)) {
          return InvalidArgumentError(at(lines.number()) + "bad list count type " + Quote(t2));
        }
        if (!ParsePlyType(t3, &p.type)) return InvalidArgumentError(at(lines.number()) + "unknown type " + Quote(t3));
        p.is_list = true;
      } else if (!ParsePlyType(t1, &p.type)) {
        return InvalidArgumentError(at(lines.number()) + "unknown property type " + Quote(t1));
      }
      std::string_view pname;
      if (!tok.Next(&pname) || !tok.AtEnd()) {
        return InvalidArgumentError(at(lines.number()) + "expected one property name");
      }
      p.name = Str(pname);
      for (const PlyProperty& q : h->elements.back().props) {
        if (q.name == p.name) return InvalidArgumentError(at(lines.number()) + "duplicate property " + Quote(pname));
      }
      h->elements.back().props.push_back(std::move(p));
      continue;
    }
    return InvalidArgumentError(at(lines.number()) + "unknown keyword " + Quote(kw));
  }
  if (!have_format) return InvalidArgumentError(Str(name) + ": bad header: no 'format' line");
  h->body_offset = lines.offset();
  h->header_lines = lines.number();
  return Status::Ok();
}

// ASCII PLY body: one element instance per line (as every writer does and the
// format description specifies), which lets us report wrong counts by line.
class PlyAsciiSource {
 public:
  PlyAsciiSource(std::string_view body, size_t header_lines, std::string_view name)
      : lines_(body), header_lines_(header_lines), name_(name) {}

  Status Begin(const PlyElement& e, uint64_t index) {
    element_ = &e;
    index_ = index;
    std::string_view line;
    while (true) {
      if (!lines_.Next(&line)) {
        return DataLossError(Str(name_) + ": file ends after line " + std::to_string(line_no()) + ": expected " +
                             std::to_string(e.count) + " " + e.name + " lines, found " + std::to_string(index));
      }
      tokens_ = Tokens(line);
      if (!tokens_.AtEnd()) return Status::Ok();
    }
  }
  Status Require(uint64_t /*bytes*/) { return Status::Ok(); }
  Status Read(PlyType t, const PlyProperty& p, double* v) {
    std::string_view tok;
    if (!tokens_.Next(&tok)) return InvalidArgumentError(Where() + "too few values: missing " + Quote(p.name));
    if (IsIntegerType(t)) {
      int64_t i = 0, lo = 0, hi = 0;
      if (!ParseInt(tok, &i)) return InvalidArgumentError(Where() + "expected an integer for " + Quote(p.name) + ", got " + Quote(tok));
      IntRange(t, &lo, &hi);
      if (i < lo || i > hi) return InvalidArgumentError(Where() + "value " + Quote(tok) + " out of range for " + Quote(p.name));
      *v = static_cast<double>(i);
    } else if (!ParseDouble(tok, v)) {
      return InvalidArgumentError(Where() + "expected a number for " + Quote(p.name) + ", got " + Quote(tok));
    }
    return Status::Ok();
  }
  Status End() {
    if (!tokens_.AtEnd()) return InvalidArgumentError(Where() + "too many values on the line (wrong property count?)");
    return Status::Ok();
  }
  Status Finish() {
    std::string_view line;
    while (lines_.Next(&line)) {
      if (!Tokens(line).AtEnd()) {
        return InvalidArgumentError(Str(name_) + ": line " + std::to_string(line_no()) +
                                    ": unexpected data after the last element (element counts too small?)");
      }
    }
    return Status::Ok();
  }
  std::string Where() const {
    return Str(name_) + ": line " + std::to_string(line_no()) + " (" + element_->name + " " + std::to_string(index_) +
           "): ";
  }

 private:
  size_t line_no() const { return header_lines_ + lines_.number(); }
  Lines lines_;
  Tokens tokens_;
  size_t header_lines_;
  std::string_view name_;
  const PlyElement* element_ = nullptr;
  uint64_t index_ = 0;
};

class PlyBinarySource {
 public:
  PlyBinarySource(std::string_view body, size_t body_offset, bool big_endian, std::string_view name)
      : d_(body), body_offset_(body_offset), swap_(big_endian != (std::endian::native == std::endian::big)),
        name_(name) {}

  Status Begin(const PlyElement& e, uint64_t index) {
    element_ = &e;
    index_ = index;
    return Status::Ok();
  }
  Status Require(uint64_t bytes) {
    if (bytes > d_.size() - pos_) {
      return DataLossError(Where() + "truncated binary data: need " + std::to_string(bytes) + " bytes at offset " +
                           std::to_string(body_offset_ + pos_) + ", file has " +
                           std::to_string(body_offset_ + d_.size()));
    }
    return Status::Ok();
  }
  Status Read(PlyType t, const PlyProperty& /*p*/, double* v) {
    const size_t n = PlySize(t);
    HC_RETURN_IF_ERROR(Require(n));
    unsigned char b[8];
    std::memcpy(b, d_.data() + pos_, n);
    pos_ += n;
    if (swap_) std::reverse(b, b + n);
    switch (t) {
      case PlyType::kInt8: { int8_t x; std::memcpy(&x, b, 1); *v = x; break; }
      case PlyType::kUint8: *v = b[0]; break;
      case PlyType::kInt16: { int16_t x; std::memcpy(&x, b, 2); *v = x; break; }
      case PlyType::kUint16: { uint16_t x; std::memcpy(&x, b, 2); *v = x; break; }
      case PlyType::kInt32: { int32_t x; std::memcpy(&x, b, 4); *v = x; break; }
      case PlyType::kUint32: { uint32_t x; std::memcpy(&x, b, 4); *v = x; break; }
      case PlyType::kFloat32: { float x; std::memcpy(&x, b, 4); *v = x; break; }
      case PlyType::kFloat64: { double x; std::memcpy(&x, b, 8); *v = x; break; }
    }
    return Status::Ok();
  }
  Status End() { return Status::Ok(); }
  Status Finish() {
    if (pos_ != d_.size()) {
      return InvalidArgumentError(Str(name_) + ": " + std::to_string(d_.size() - pos_) +
                                  " unexpected bytes after the last element at offset " +
                                  std::to_string(body_offset_ + pos_) + " (element counts too small?)");
    }
    return Status::Ok();
  }
  std::string Where() const {
    return Str(name_) + ": " + element_->name + " " + std::to_string(index_) + ": ";
  }

 private:
  std::string_view d_;
  size_t pos_ = 0;
  size_t body_offset_;
  bool swap_;
  std::string_view name_;
  const PlyElement* element_ = nullptr;
  uint64_t index_ = 0;
};

// Assigns each property its meaning and sizes the mesh's arrays.
Status PlanPly(PlyHeader& h, std::string_view name, size_t body_size, TriangleMesh& mesh) {
  PlyElement* vertex = nullptr;
  for (PlyElement& e : h.elements) {
    if (e.name == "vertex") vertex = &e;
  }
  if (vertex == nullptr) return InvalidArgumentError(Str(name) + ": bad header: no 'vertex' element");
  if (vertex->count >= VertexId::kInvalid) {
    return InvalidArgumentError(Str(name) + ": bad header: too many vertices (" + std::to_string(vertex->count) + ")");
  }
  // Every instance of an element with properties takes at least one byte, so a
  // count above the body size is corrupt; checking first keeps a forged count
  // from allocating gigabytes.
  for (const PlyElement& e : h.elements) {
    if (!e.props.empty() && e.count > body_size) {
      return DataLossError(Str(name) + ": element '" + e.name + "' declares " + std::to_string(e.count) +
                           " entries but only " + std::to_string(body_size) + " bytes follow the header");
    }
  }
  const size_t nv = static_cast<size_t>(vertex->count);
  int have[10] = {};
  for (PlyProperty& p : vertex->props) {
    if (p.is_list) continue;
    const std::string& n = p.name;
    if (n == "x") p.role = Role::kX;
    else if (n == "y") p.role = Role::kY;
    else if (n == "z") p.role = Role::kZ;
    else if (n == "nx") p.role = Role::kNx;
    else if (n == "ny") p.role = Role::kNy;
    else if (n == "nz") p.role = Role::kNz;
    else if (n == "red" || n == "diffuse_red") p.role = Role::kRed;
    else if (n == "green" || n == "diffuse_green") p.role = Role::kGreen;
    else if (n == "blue" || n == "diffuse_blue") p.role = Role::kBlue;
    else if (IsIntegerType(p.type)) p.role = Role::kIntAttr;
    if (p.role >= Role::kX && p.role <= Role::kBlue) {
      int& seen = have[static_cast<int>(p.role)];
      if (seen) return InvalidArgumentError(Str(name) + ": bad header: vertex property " + Quote(n) + " given twice");
      seen = 1;
    }
  }
  const auto role_has = [&](Role r) { return have[static_cast<int>(r)] != 0; };
  for (Role r : {Role::kX, Role::kY, Role::kZ}) {
    if (!role_has(r)) return InvalidArgumentError(Str(name) + ": bad header: vertex element lacks x, y or z");
  }
  const int normals = role_has(Role::kNx) + role_has(Role::kNy) + role_has(Role::kNz);
  if (normals != 0 && normals != 3) return InvalidArgumentError(Str(name) + ": bad header: vertex has only some of nx, ny, nz");
  const int colours = role_has(Role::kRed) + role_has(Role::kGreen) + role_has(Role::kBlue);
  if (colours != 0 && colours != 3) return InvalidArgumentError(Str(name) + ": bad header: vertex has only some of red, green, blue");

  mesh.positions.assign(nv, Eigen::Vector3d::Zero());
  if (normals == 3) mesh.normals.assign(nv, Eigen::Vector3d::Zero());
  if (colours == 3) mesh.colors.assign(nv, Rgb8{0, 0, 0});
  for (PlyProperty& p : vertex->props) {
    if (p.role == Role::kIntAttr) {
      std::vector<int32_t>& a = mesh.int_attributes[p.name];
      a.assign(nv, 0);
      p.attr = &a;
    }
  }

  for (PlyElement& e : h.elements) {
    if (e.name != "face") continue;
    bool found = false;
    for (PlyProperty& p : e.props) {
      if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
      if (!p.is_list || !IsIntegerType(p.type) || found) {
        return InvalidArgumentError(Str(name) + ": bad header: face " + Quote(p.name) +
                                    " must be one list of integers");
      }
      p.role = Role::kFaceIndices;
      found = true;
    }
    if (!found && e.count > 0) {
      return InvalidArgumentError(Str(name) + ": bad header: face element has no 'vertex_indices' list");
    }
    mesh.faces.reserve(static_cast<size_t>(e.count));
  }
  // Map pointers are stable; no further insertions into int_attributes follow.
  return Status::Ok();
}

template <typename Source>
Status ReadPlyBody(Source& src, const PlyHeader& h, TriangleMesh& mesh) {
  const size_t nv = mesh.positions.size();
  std::vector<uint32_t> corners;
  for (const PlyElement& e : h.elements) {
    if (e.props.empty()) continue;  // nothing stored per instance
    const bool is_vertex = e.name == "vertex";
    for (uint64_t i = 0; i < e.count; ++i) {
      HC_RETURN_IF_ERROR(src.Begin(e, i));
      for (const PlyProperty& p : e.props) {
        double v = 0.0;
        if (p.is_list) {
          HC_RETURN_IF_ERROR(src.Read(p.count_type, p, &v));
          if (v < 0) return InvalidArgumentError(src.Where() + "negative list length for " + Quote(p.name));
          const uint64_t n = static_cast<uint64_t>(v);
          HC_RETURN_IF_ERROR(src.Require(n * PlySize(p.type)));
          if (p.role == Role::kFaceIndices) {
            if (n < 3) {
              return InvalidArgumentError(src.Where() + "face has " + std::to_string(n) + " vertices; at least 3 needed");
            }
            corners.clear();
            for (uint64_t k = 0; k < n; ++k) {
              HC_RETURN_IF_ERROR(src.Read(p.type, p, &v));
              if (!(v >= 0 && v < static_cast<double>(nv))) {
                return InvalidArgumentError(src.Where() + "vertex index " + std::to_string(static_cast<int64_t>(v)) +
                                            " out of range (" + std::to_string(nv) + " vertices)");
              }
              corners.push_back(static_cast<uint32_t>(v));
            }
            if (mesh.faces.size() + (n - 2) >= FaceId::kInvalid) {
              return InvalidArgumentError(src.Where() + "too many faces");
            }
            AddFan(mesh, corners);
          } else {
            for (uint64_t k = 0; k < n; ++k) HC_RETURN_IF_ERROR(src.Read(p.type, p, &v));
          }
          continue;
        }
        HC_RETURN_IF_ERROR(src.Read(p.type, p, &v));
        if (!is_vertex) continue;
        const size_t vi = static_cast<size_t>(i);
        switch (p.role) {
          case Role::kX: mesh.positions[vi].x() = v; break;
          case Role::kY: mesh.positions[vi].y() = v; break;
          case Role::kZ: mesh.positions[vi].z() = v; break;
          case Role::kNx: mesh.normals[vi].x() = v; break;
          case Role::kNy: mesh.normals[vi].y() = v; break;
          case Role::kNz: mesh.normals[vi].z() = v; break;
          case Role::kRed: case Role::kGreen: case Role::kBlue: {
            // Integer channels are 0..255 (clamped); float channels 0..1.
            const uint8_t c = IsIntegerType(p.type) ? static_cast<uint8_t>(std::clamp(v, 0.0, 255.0))
                                                    : ColorFromUnit(v);
            mesh.colors[vi][static_cast<int>(p.role) - static_cast<int>(Role::kRed)] = c;
            break;
          }
          case Role::kIntAttr:
            if (v > static_cast<double>(INT32_MAX)) {
              return InvalidArgumentError(src.Where() + "value of " + Quote(p.name) + " does not fit in int32");
            }
            (*p.attr)[vi] = static_cast<int32_t>(v);
            break;
          default: break;
        }
      }
      HC_RETURN_IF_ERROR(src.End());
    }
  }
  return src.Finish();
}

Result<TriangleMesh> ParsePlyImpl(std::string_view data, std::string_view name) {
  PlyHeader h;
  HC_RETURN_IF_ERROR(ParsePlyHeader(data, name, &h));
  const std::string_view body = data.substr(h.body_offset);
  TriangleMesh mesh;
  HC_RETURN_IF_ERROR(PlanPly(h, name, body.size(), mesh));
  if (h.encoding == PlyEncoding::kAscii) {
    PlyAsciiSource src(body, h.header_lines, name);
    HC_RETURN_IF_ERROR(ReadPlyBody(src, h, mesh));
  } else {
    PlyBinarySource src(body, h.body_offset, h.encoding == PlyEncoding::kBinaryBig, name);
    HC_RETURN_IF_ERROR(ReadPlyBody(src, h, mesh));
  }
  mesh.faces.shrink_to_fit();
  return mesh;
}

// Little-endian byte output independent of the host's byte order.
template <typename T>
void PutLe(std::string& out, T value) {
  using U = std::conditional_t<sizeof(T) == 8, uint64_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint8_t>>;
  U u;
  std::memcpy(&u, &value, sizeof u);
  char b[sizeof u];
  for (size_t i = 0; i < sizeof u; ++i) b[i] = static_cast<char>((u >> (8 * i)) & 0xff);
  out.append(b, sizeof u);
}

// ---------------------------------------------------------------- OFF

// Next line with content, comments ('#' to end of line) removed.
bool NextContentLine(Lines& lines, Tokens* tokens) {
  std::string_view line;
  while (lines.Next(&line)) {
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    *tokens = Tokens(line);
    if (!tokens->AtEnd()) return true;
  }
  return false;
}

bool LooksFloat(std::string_view tok) { return tok.find_first_of(".eEnN") != std::string_view::npos; }

Result<TriangleMesh> ParseOffImpl(std::string_view data, std::string_view name) {
  Lines lines(data);
  Tokens tok;
  const auto at = [&]() { return Str(name) + ": line " + std::to_string(lines.number()) + ": "; };
  if (!NextContentLine(lines, &tok)) return InvalidArgumentError(Str(name) + ": empty OFF file");
  bool has_st = false, has_c = false, has_n = false;
  std::string_view first;
  Tokens counts_tokens = tok;
  tok.Next(&first);
  if (first.size() >= 3 && first.substr(first.size() - 3) == "OFF") {
    std::string_view prefix = first.substr(0, first.size() - 3);
    if (prefix.substr(0, std::min<size_t>(2, prefix.size())) == "ST") { has_st = true; prefix.remove_prefix(2); }
    if (!prefix.empty() && prefix.front() == 'C') { has_c = true; prefix.remove_prefix(1); }
    if (!prefix.empty() && prefix.front() == 'N') { has_n = true; prefix.remove_prefix(1); }
    if (!prefix.empty()) {
      return InvalidArgumentError(at() + "unsupported OFF variant " + Quote(first) + " (only [ST][C][N]OFF)");
    }
    Tokens rest = tok;
    std::string_view word;
    if (rest.Next(&word) && word == "BINARY") return InvalidArgumentError(at() + "binary OFF is not supported");
    if (tok.AtEnd()) {
      if (!NextContentLine(lines, &tok)) return DataLossError(Str(name) + ": file ends before the counts line");
    }
    counts_tokens = tok;
  }
  // Counts: vertices faces [edges].
  int64_t counts[3] = {0, 0, 0};
  {
    std::string_view c;
    int k = 0;
    while (counts_tokens.Next(&c)) {
      if (k == 3 || !ParseInt(c, &counts[k]) || counts[k] < 0) {
        return InvalidArgumentError(at() + "bad header: expected '<vertices> <faces> [<edges>]', got " + Quote(c));
      }
      ++k;
    }
    if (k < 2) return InvalidArgumentError(at() + "bad header: expected '<vertices> <faces> [<edges>]'");
  }
  const uint64_t nv = static_cast<uint64_t>(counts[0]);
  const uint64_t nf = static_cast<uint64_t>(counts[1]);
  // Each vertex or face line takes at least two bytes.
  if (nv > data.size() || nf > data.size() || nv >= VertexId::kInvalid) {
    return DataLossError(at() + "counts (" + std::to_string(nv) + " vertices, " + std::to_string(nf) +
                         " faces) do not fit in a file of " + std::to_string(data.size()) + " bytes");
  }
  TriangleMesh mesh;
  mesh.positions.resize(nv);
  if (has_n) mesh.normals.resize(nv);
  if (has_c) mesh.colors.resize(nv);
  const size_t base = 3 + (has_n ? 3 : 0) + (has_st ? 2 : 0);
  for (uint64_t i = 0; i < nv; ++i) {
    if (!NextContentLine(lines, &tok)) {
      return DataLossError(Str(name) + ": file ends after line " + std::to_string(lines.number()) + ": expected " +
                           std::to_string(nv) + " vertices, found " + std::to_string(i));
    }
    const std::string where = at() + "(vertex " + std::to_string(i) + ") ";
    const size_t n = tok.Remaining();
    const size_t ncolour = n - std::min(n, base);
    if (n < base || (has_c ? (ncolour != 3 && ncolour != 4) : ncolour != 0)) {
      return InvalidArgumentError(where + "expected " + std::to_string(base) + (has_c ? " + 3 or 4 colour" : "") +
                                  " values, found " + std::to_string(n));
    }
    double v[13];
    std::string_view t[13];
    for (size_t k = 0; k < n; ++k) {
      tok.Next(&t[k]);
      if (!ParseDouble(t[k], &v[k])) return InvalidArgumentError(where + "expected a number, got " + Quote(t[k]));
    }
    mesh.positions[i] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (has_n) mesh.normals[i] = Eigen::Vector3d(v[3], v[4], v[5]);
    if (has_c) {
      // Geomview writes 0..1 floats; many tools write 0..255 integers.
      const size_t c0 = 3 + (has_n ? 3 : 0);
      const bool floats = LooksFloat(t[c0]) || LooksFloat(t[c0 + 1]) || LooksFloat(t[c0 + 2]);
      for (int k = 0; k < 3; ++k) {
        const double c = v[c0 + k];
        if (floats) {
          mesh.colors[i][k] = ColorFromUnit(c);
        } else if (c < 0 || c > 255) {
          return InvalidArgumentError(where + "colour " + Quote(t[c0 + k]) + " outside 0..255");
        } else {
          mesh.colors[i][k] = static_cast<uint8_t>(c);
        }
      }
    }
  }
  mesh.faces.reserve(nf);
  std::vector<uint32_t> corners;
  for (uint64_t i = 0; i < nf; ++i) {
    if (!NextContentLine(lines, &tok)) {
      return DataLossError(Str(name) + ": file ends after line " + std::to_string(lines.number()) + ": expected " +
                           std::to_string(nf) + " faces, found " + std::to_string(i));
    }
    const std::string where = at() + "(face " + std::to_string(i) + ") ";
    std::string_view t;
    int64_t n = 0;
    tok.Next(&t);
    if (!ParseInt(t, &n)) return InvalidArgumentError(where + "expected a vertex count, got " + Quote(t));
    if (n < 3) return InvalidArgumentError(where + "face has " + std::to_string(n) + " vertices; at least 3 needed");
    const size_t rest = tok.Remaining();
    // After the indices an optional colour: an index into a colour map, or 3/4 values.
    if (rest < static_cast<size_t>(n) || rest - static_cast<size_t>(n) > 4) {
      return InvalidArgumentError(where + "face declares " + std::to_string(n) + " vertices but the line has " +
                                  std::to_string(rest) + " values after the count");
    }
    corners.clear();
    for (int64_t k = 0; k < n; ++k) {
      int64_t idx = 0;
      tok.Next(&t);
      if (!ParseInt(t, &idx)) return InvalidArgumentError(where + "expected a vertex index, got " + Quote(t));
      if (idx < 0 || static_cast<uint64_t>(idx) >= nv) {
        return InvalidArgumentError(where + "vertex index " + std::to_string(idx) + " out of range (" +
                                    std::to_string(nv) + " vertices)");
      }
      corners.push_back(static_cast<uint32_t>(idx));
    }
    while (tok.Next(&t)) {
      double ignored;
      if (!ParseDouble(t, &ignored)) return InvalidArgumentError(where + "expected a colour value, got " + Quote(t));
    }
    if (mesh.faces.size() + corners.size() >= FaceId::kInvalid) return InvalidArgumentError(where + "too many faces");
    AddFan(mesh, corners);
  }
  if (NextContentLine(lines, &tok)) {
    return InvalidArgumentError(at() + "unexpected data after the last face (counts too small?)");
  }
  return mesh;
}

// ---------------------------------------------------------------- OBJ

bool IsKnownObjKeyword(std::string_view kw) {
  // Statements of the OBJ format that carry nothing a TriangleMesh stores.
  static constexpr std::string_view kSkipped[] = {
      "vt", "vp", "l", "p", "o", "g", "s", "mg", "usemtl", "mtllib", "maplib", "usemap", "bevel", "c_interp",
      "d_interp", "lod", "shadow_obj", "trace_obj", "cstype", "deg", "bmat", "step", "curv", "curv2", "surf",
      "parm", "trim", "hole", "scrv", "sp", "end", "con", "call", "csh"};
  return std::find(std::begin(kSkipped), std::end(kSkipped), kw) != std::end(kSkipped);
}

Result<TriangleMesh> ParseObjImpl(std::string_view data, std::string_view name) {
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> vn;
  std::vector<std::pair<uint32_t, uint32_t>> vertex_normal;  // (vertex, vn) per corner that names one
  size_t coloured = 0;
  Lines lines(data);
  Tokens tok;
  std::vector<uint32_t> corners;
  const auto at = [&]() { return Str(name) + ": line " + std::to_string(lines.number()) + ": "; };
  // OBJ indices are 1-based; negative ones count back from the last vertex so far.
  const auto resolve = [](int64_t idx, size_t count, uint32_t* out) {
    if (idx > 0 && static_cast<uint64_t>(idx) <= count) {
      *out = static_cast<uint32_t>(idx - 1);
      return true;
    }
    if (idx < 0 && static_cast<uint64_t>(-idx) <= count) {
      *out = static_cast<uint32_t>(static_cast<int64_t>(count) + idx);
      return true;
    }
    return false;
  };
  while (NextContentLine(lines, &tok)) {
    std::string_view kw, t;
    tok.Next(&kw);
    if (kw == "v") {
      double v[6];
      size_t n = 0;
      while (tok.Next(&t)) {
        if (n == 6 || !ParseDouble(t, &v[n])) {
          return InvalidArgumentError(at() + "bad vertex: expected 3, 4 or 6 numbers, got " + Quote(t));
        }
        ++n;
      }
      if (n != 3 && n != 4 && n != 6) {
        return InvalidArgumentError(at() + "bad vertex: expected 3, 4 or 6 numbers, found " + std::to_string(n));
      }
      if (mesh.positions.size() + 1 >= VertexId::kInvalid) return InvalidArgumentError(at() + "too many vertices");
      mesh.positions.emplace_back(v[0], v[1], v[2]);  // a 4th (w) value is a weight, ignored
      if (n == 6) {
        mesh.colors.resize(mesh.positions.size(), Rgb8{0, 0, 0});
        mesh.colors.back() = {ColorFromUnit(v[3]), ColorFromUnit(v[4]), ColorFromUnit(v[5])};
        ++coloured;
      }
    } else if (kw == "vn") {
      double v[3];
      size_t n = 0;
      while (tok.Next(&t)) {
        if (n == 3 || !ParseDouble(t, &v[n])) return InvalidArgumentError(at() + "bad normal: expected 3 numbers, got " + Quote(t));
        ++n;
      }
      if (n != 3) return InvalidArgumentError(at() + "bad normal: expected 3 numbers, found " + std::to_string(n));
      vn.emplace_back(v[0], v[1], v[2]);
    } else if (kw == "f") {
      corners.clear();
      while (tok.Next(&t)) {
        // v, v/vt, v//vn or v/vt/vn
        const size_t s1 = t.find('/');
        const std::string_view vs = t.substr(0, s1);
        int64_t idx = 0;
        uint32_t vi = 0;
        if (!ParseInt(vs, &idx)) return InvalidArgumentError(at() + "bad face corner " + Quote(t));
        if (!resolve(idx, mesh.positions.size(), &vi)) {
          return InvalidArgumentError(at() + "vertex index " + std::to_string(idx) + " out of range (" +
                                      std::to_string(mesh.positions.size()) + " vertices so far)");
        }
        if (s1 != std::string_view::npos) {
          const size_t s2 = t.find('/', s1 + 1);
          if (s2 != std::string_view::npos) {
            int64_t ni = 0;
            uint32_t nvi = 0;
            const std::string_view ns = t.substr(s2 + 1);
            if (!ParseInt(ns, &ni) || !resolve(ni, vn.size(), &nvi)) {
              return InvalidArgumentError(at() + "bad normal index in face corner " + Quote(t));
            }
            vertex_normal.emplace_back(vi, nvi);
          }
        }
        corners.push_back(vi);
      }
      if (corners.size() < 3) {
        return InvalidArgumentError(at() + "face has " + std::to_string(corners.size()) + " vertices; at least 3 needed");
      }
      if (mesh.faces.size() + corners.size() >= FaceId::kInvalid) return InvalidArgumentError(at() + "too many faces");
      AddFan(mesh, corners);
    } else if (!IsKnownObjKeyword(kw)) {
      return InvalidArgumentError(at() + "unknown statement " + Quote(kw));
    }
  }
  // Colours only when every vertex has them (the extension is per line).
  if (coloured != mesh.positions.size()) mesh.colors.clear();
  // OBJ indexes normals separately; a TriangleMesh stores one per vertex, so a
  // vertex takes the normal its corners name (the last one if they disagree).
  if (!vertex_normal.empty()) {
    mesh.normals.assign(mesh.positions.size(), Eigen::Vector3d::Zero());
    for (const auto& [v, n] : vertex_normal) mesh.normals[v] = vn[n];
  }
  return mesh;
}

}  // namespace

// ---------------------------------------------------------------- public API

Result<TriangleMesh> ParsePly(std::string_view data, std::string_view name) {
  return Guarded(name, [&] { return ParsePlyImpl(data, name); });
}
Result<TriangleMesh> ParseOff(std::string_view data, std::string_view name) {
  return Guarded(name, [&] { return ParseOffImpl(data, name); });
}
Result<TriangleMesh> ParseObj(std::string_view data, std::string_view name) {
  return Guarded(name, [&] { return ParseObjImpl(data, name); });
}

Result<std::string> EncodePly(const TriangleMesh& mesh, PlyFormat format) {
  HC_RETURN_IF_ERROR(CheckWritable(mesh));
  if (mesh.num_vertices() > static_cast<size_t>(INT32_MAX)) {
    return InvalidArgumentError("PLY writer: more than 2^31-1 vertices");
  }
  std::vector<std::pair<const std::string*, const std::vector<int32_t>*>> attrs;
  for (const auto& [attr_name, values] : mesh.int_attributes) {
    if (values.empty()) continue;
    const bool bad = attr_name.empty() ||
                     std::any_of(attr_name.begin(), attr_name.end(), [](char c) {
                       return IsBlank(c) || c == '\n' || static_cast<unsigned char>(c) < 0x20;
                     });
    if (bad) return InvalidArgumentError("PLY writer: int attribute name " + Quote(attr_name) + " is not a PLY name");
    attrs.emplace_back(&attr_name, &values);
  }
  const bool ascii = format == PlyFormat::kAscii;
  std::string out;
  out += "ply\nformat ";
  out += ascii ? "ascii" : "binary_little_endian";
  out += " 1.0\ncomment written by hullcast\nelement vertex ";
  AppendInt(out, static_cast<int64_t>(mesh.num_vertices()));
  out += "\nproperty double x\nproperty double y\nproperty double z\n";
  if (mesh.has_normals()) out += "property double nx\nproperty double ny\nproperty double nz\n";
  if (mesh.has_colors()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& [attr_name, values] : attrs) out += "property int " + *attr_name + "\n";
  out += "element face ";
  AppendInt(out, static_cast<int64_t>(mesh.num_faces()));
  out += "\nproperty list uchar int vertex_indices\nend_header\n";

  const size_t nv = mesh.num_vertices();
  if (ascii) {
    out.reserve(out.size() + nv * 64 + mesh.num_faces() * 24);
    for (size_t i = 0; i < nv; ++i) {
      const auto put3 = [&out](const Eigen::Vector3d& p) {
        for (int k = 0; k < 3; ++k) {
          if (k) out += ' ';
          AppendDouble(out, p[k]);
        }
      };
      put3(mesh.positions[i]);
      if (mesh.has_normals()) {
        out += ' ';
        put3(mesh.normals[i]);
      }
      if (mesh.has_colors()) {
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          AppendInt(out, mesh.colors[i][k]);
        }
      }
      for (const auto& [attr_name, values] : attrs) {
        out += ' ';
        AppendInt(out, (*values)[i]);
      }
      out += '\n';
    }
    for (const Triangle& t : mesh.faces) {
      out += '3';
      for (VertexId v : t) {
        out += ' ';
        AppendInt(out, v.value);
      }
      out += '\n';
    }
  } else {
    const size_t stride = 24 + (mesh.has_normals() ? 24 : 0) + (mesh.has_colors() ? 3 : 0) + 4 * attrs.size();
    out.reserve(out.size() + nv * stride + mesh.num_faces() * 13);
    for (size_t i = 0; i < nv; ++i) {
      for (int k = 0; k < 3; ++k) PutLe(out, mesh.positions[i][k]);
      if (mesh.has_normals()) {
        for (int k = 0; k < 3; ++k) PutLe(out, mesh.normals[i][k]);
      }
      if (mesh.has_colors()) out.append(reinterpret_cast<const char*>(mesh.colors[i].data()), 3);
      for (const auto& [attr_name, values] : attrs) PutLe(out, (*values)[i]);
    }
    for (const Triangle& t : mesh.faces) {
      out += static_cast<char>(3);
      for (VertexId v : t) PutLe(out, static_cast<int32_t>(v.value));
    }
  }
  return out;
}

Result<std::string> EncodeOff(const TriangleMesh& mesh) {
  HC_RETURN_IF_ERROR(CheckWritable(mesh));
  std::string out;
  out.reserve(mesh.num_vertices() * 64 + mesh.num_faces() * 24 + 32);
  if (mesh.has_colors()) out += 'C';
  if (mesh.has_normals()) out += 'N';
  out += "OFF\n";
  AppendInt(out, static_cast<int64_t>(mesh.num_vertices()));
  out += ' ';
  AppendInt(out, static_cast<int64_t>(mesh.num_faces()));
  out += " 0\n";
  for (size_t i = 0; i < mesh.num_vertices(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k) out += ' ';
      AppendDouble(out, mesh.positions[i][k]);
    }
    if (mesh.has_normals()) {
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        AppendDouble(out, mesh.normals[i][k]);
      }
    }
    if (mesh.has_colors()) {
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        AppendInt(out, mesh.colors[i][k]);
      }
      out += " 255";
    }
    out += '\n';
  }
  for (const Triangle& t : mesh.faces) {
    out += '3';
    for (VertexId v : t) {
      out += ' ';
      AppendInt(out, v.value);
    }
    out += '\n';
  }
  return out;
}

Result<std::string> EncodeObj(const TriangleMesh& mesh) {
  HC_RETURN_IF_ERROR(CheckWritable(mesh));
  std::string out;
  out.reserve(mesh.num_vertices() * (mesh.has_normals() ? 128 : 64) + mesh.num_faces() * 32 + 32);
  out += "# written by hullcast\n";
  for (size_t i = 0; i < mesh.num_vertices(); ++i) {
    out += 'v';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      AppendDouble(out, mesh.positions[i][k]);
    }
    if (mesh.has_colors()) {
      // 0..1 floats (the MeshLab convention); c/255 rounds back to c on read.
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        AppendDouble(out, mesh.colors[i][k] / 255.0);
      }
    }
    out += '\n';
  }
  if (mesh.has_normals()) {
    for (const Eigen::Vector3d& n : mesh.normals) {
      out += "vn";
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        AppendDouble(out, n[k]);
      }
      out += '\n';
    }
  }
  for (const Triangle& t : mesh.faces) {
    out += 'f';
    for (VertexId v : t) {
      out += ' ';
      AppendInt(out, static_cast<int64_t>(v.value) + 1);
      if (mesh.has_normals()) {
        out += "//";
        AppendInt(out, static_cast<int64_t>(v.value) + 1);
      }
    }
    out += '\n';
  }
  return out;
}

Result<TriangleMesh> ReadPly(const std::string& path) {
  HC_ASSIGN_OR_RETURN(const std::string data, ReadFileBytes(path));
  return ParsePly(data, path);
}
Result<TriangleMesh> ReadOff(const std::string& path) {
  HC_ASSIGN_OR_RETURN(const std::string data, ReadFileBytes(path));
  return ParseOff(data, path);
}
Result<TriangleMesh> ReadObj(const std::string& path) {
  HC_ASSIGN_OR_RETURN(const std::string data, ReadFileBytes(path));
  return ParseObj(data, path);
}

Result<TriangleMesh> ReadMesh(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == "ply") return ReadPly(path);
  if (ext == "off") return ReadOff(path);
  if (ext == "obj") return ReadObj(path);
  return InvalidArgumentError(path + ": unknown mesh file extension (expected .ply, .off or .obj)");
}

Status WritePly(const std::string& path, const TriangleMesh& mesh, PlyFormat format) {
  HC_ASSIGN_OR_RETURN(const std::string data, EncodePly(mesh, format));
  return WriteFileBytes(path, data);
}
Status WriteOff(const std::string& path, const TriangleMesh& mesh) {
  HC_ASSIGN_OR_RETURN(const std::string data, EncodeOff(mesh));
  return WriteFileBytes(path, data);
}
Status WriteObj(const std::string& path, const TriangleMesh& mesh) {
  HC_ASSIGN_OR_RETURN(const std::string data, EncodeObj(mesh));
  return WriteFileBytes(path, data);
}

Status WriteMesh(const std::string& path, const TriangleMesh& mesh) {
  const std::string ext = LowerExtension(path);
  if (ext == "ply") return WritePly(path, mesh, PlyFormat::kBinaryLittleEndian);
  if (ext == "off") return WriteOff(path, mesh);
  if (ext == "obj") return WriteObj(path, mesh);
  return InvalidArgumentError(path + ": unknown mesh file extension (expected .ply, .off or .obj)");
}

Result<TriangleMesh> ReadPly(std::istream& in, std::string_view name) {
  HC_ASSIGN_OR_RETURN(const std::string data, SlurpStream(in, name));
  return ParsePly(data, name);
}
Result<TriangleMesh> ReadOff(std::istream& in, std::string_view name) {
  HC_ASSIGN_OR_RETURN(const std::string data, SlurpStream(in, name));
  return ParseOff(data, name);
}
Result<TriangleMesh> ReadObj(std::istream& in, std::string_view name) {
  HC_ASSIGN_OR_RETURN(const std::string data, SlurpStream(in, name));
  return ParseObj(data, name);
}
Status WritePly(std::ostream& out, const TriangleMesh& mesh, PlyFormat format) {
  return PutStream(out, EncodePly(mesh, format));
}
Status WriteOff(std::ostream& out, const TriangleMesh& mesh) { return PutStream(out, EncodeOff(mesh)); }
Status WriteObj(std::ostream& out, const TriangleMesh& mesh) { return PutStream(out, EncodeObj(mesh)); }

}  // namespace hullcast
