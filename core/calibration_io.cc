#include "core/calibration_io.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

namespace hullcast {

namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------- helpers

// A token as it may be shown in an error message: control and non-ASCII bytes
// escaped (binary garbage must not garble the terminal), long tokens cut.
std::string Printable(std::string_view token) {
  std::string out;
  constexpr size_t kMaxShown = 24;
  for (size_t i = 0; i < token.size() && i < kMaxShown; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f && c != '\'') {
      out.push_back(static_cast<char>(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      out += buf;
    }
  }
  if (token.size() > kMaxShown) out += "...";
  return out;
}

// Shortest text that reads back to exactly `v` (std::to_chars round-trip guarantee).
std::string ExactDouble(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// Parses a whole token as a finite double; nullopt otherwise.
std::optional<double> ParseDouble(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double v = 0;
  const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
  if (r.ec != std::errc() || r.ptr != token.data() + token.size()) return std::nullopt;
  return v;
}

std::string ShapeText(long rows, long cols) { return std::to_string(rows) + "x" + std::to_string(cols); }

std::string FormatRow(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    if (i) s += ' ';
    s += ExactDouble(m(i / m.cols(), i % m.cols()));
  }
  return s + "]";
}

Result<std::string> ReadTextFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return NotFoundError(path + ": no such file");
  if (fs::is_directory(st)) return InvalidArgumentError(path + ": is a directory, expected a calibration file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return IoError(path + ": read failed: " + std::strerror(errno));
  return ss.str();
}

Status WriteTextFile(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return IoError(path + ": cannot open for writing: " + std::strerror(errno));
  out << content;
  out.close();
  if (!out) return IoError(path + ": write failed: " + std::strerror(errno));
  return Status::Ok();
}

bool IsBlank(const std::string& text) {
  return std::all_of(text.begin(), text.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); });
}

std::string Stem(const std::string& path) { return fs::path(path).stem().string(); }

std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// Hand-written and third-party files carry rotations rounded to a few digits, so
// a near-rotation (|RᵀR − I| < 1e-3) is projected onto SO(3) by SVD (the nearest
// rotation in the Frobenius norm); anything further off is an error, not a
// rotation. Exact rotations (our own files) are left bit-for-bit unchanged.
Result<Eigen::Matrix3d> CheckRotation(const Eigen::Matrix3d& R, const std::string& where) {
  if (!R.allFinite()) return InvalidArgumentError(where + ": not finite");
  const double det = R.determinant();
  if (!(det > 0)) {
    return InvalidArgumentError(where + ": det = " + ExactDouble(det) + ", not a right-handed rotation");
  }
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth <= 1e-12) return R;
  if (orth > 1e-3) {
    return InvalidArgumentError(where + ": not a rotation (|RᵀR − I| = " + ExactDouble(orth) + ")");
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return Eigen::Matrix3d(svd.matrixU() * svd.matrixV().transpose());
}

Eigen::Matrix3d RotationFromRodrigues(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
}

// Intrinsics must be a camera matrix proper: upper triangular, last row [0 0 1],
// positive focal lengths.
Status CheckIntrinsics(const Eigen::Matrix3d& K, const std::string& where) {
  if (!K.allFinite()) return InvalidArgumentError(where + ": not finite");
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    return InvalidArgumentError(where + ": expected [fx s cx; 0 fy cy; 0 0 1], got rows " +
                                FormatRow(K.row(0)) + " " + FormatRow(K.row(1)) + " " + FormatRow(K.row(2)));
  }
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) {
    return InvalidArgumentError(where + ": focal lengths must be positive, got fx = " + ExactDouble(K(0, 0)) +
                                ", fy = " + ExactDouble(K(1, 1)));
  }
  return Status::Ok();
}

Result<Distortion> DistortionFromValues(const std::vector<double>& values, const std::string& where) {
  if (values.size() != 0 && values.size() != 4 && values.size() != 5 && values.size() != 8) {
    return InvalidArgumentError(where + ": expected 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
                                std::to_string(values.size()));
  }
  Distortion d;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return InvalidArgumentError(where + ": coefficient " + std::to_string(i) + " is not finite");
    d.coeffs[i] = values[i];
  }
  return d;
}

Status CheckWritable(const Camera& camera, const std::string& what) {
  if (camera.width <= 0 || camera.height <= 0) {
    return InvalidArgumentError("image size is unknown (" + ShapeText(camera.width, camera.height) + "): " + what +
                                " needs it (for projection-matrix inputs pass --width/--height)");
  }
  return camera.Validate();
}

// ---------------------------------------------------------------- OpenCV FileStorage

// OpenCV reports parse errors as cv::Exception whose func or err holds
// "<file>(<line>): <message>"; pull the line out so it can be corrected for
// the header we may have prepended.
std::string DescribeCvException(const cv::Exception& e, int line_offset) {
  for (const std::string* s : {&e.func, &e.err}) {
    const size_t open = s->find('(');
    const size_t close = s->find("): ");
    if (open != std::string::npos && close != std::string::npos && close > open + 1) {
      const std::string number = s->substr(open + 1, close - open - 1);
      if (std::all_of(number.begin(), number.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
        const int line = std::max(1, std::atoi(number.c_str()) - line_offset);
        return "line " + std::to_string(line) + ": " + s->substr(close + 3);
      }
    }
  }
  return e.err;
}

std::string CvNodeKind(const cv::FileNode& n) {
  if (n.isInt()) return "an integer";
  if (n.isReal()) return "a number";
  if (n.isString()) return "the string '" + Printable(n.string()) + "'";
  if (n.isSeq()) return "a sequence";
  if (n.isMap()) return "a map";
  return "nothing";
}

// A matrix key: an !!opencv-matrix (any depth, converted to double) or a plain
// sequence of numbers (returned as one row).
Result<Eigen::MatrixXd> ReadCvMatrix(const cv::FileNode& node, const std::string& where) {
  try {
    if (node.isSeq()) {
      Eigen::MatrixXd m(1, static_cast<Eigen::Index>(node.size()));
      for (int i = 0; i < static_cast<int>(node.size()); ++i) {
        const cv::FileNode e = node[i];
        if (!e.isInt() && !e.isReal()) {
          return InvalidArgumentError(where + "[" + std::to_string(i) + "]: expected a number, got " + CvNodeKind(e));
        }
        m(0, i) = static_cast<double>(e);
      }
      return m;
    }
    if (!node.isMap() || node["data"].isNone() || node["rows"].isNone() || node["cols"].isNone()) {
      return InvalidArgumentError(where + ": expected an !!opencv-matrix (rows, cols, dt, data), got " + CvNodeKind(node));
    }
    cv::Mat mat;
    node >> mat;
    if (mat.empty()) return InvalidArgumentError(where + ": empty matrix");
    if (mat.channels() != 1) return InvalidArgumentError(where + ": expected one channel, got " + std::to_string(mat.channels()));
    cv::Mat as_double;
    mat.convertTo(as_double, CV_64F);
    Eigen::MatrixXd m;
    cv::cv2eigen(as_double, m);
    if (!m.allFinite()) return InvalidArgumentError(where + ": contains non-finite values");
    return m;
  } catch (const cv::Exception& e) {
    return InvalidArgumentError(where + ": malformed matrix: " + e.err);
  }
}

Result<int> ReadCvPositiveInt(const cv::FileNode& root, const std::string& key, const std::string& source) {
  const cv::FileNode n = root[key];
  if (n.isNone()) return InvalidArgumentError(source + ": " + key + ": missing");
  if (!n.isInt()) return InvalidArgumentError(source + ": " + key + ": expected an integer, got " + CvNodeKind(n));
  const int v = static_cast<int>(n);
  if (v <= 0) return InvalidArgumentError(source + ": " + key + ": expected a positive integer, got " + std::to_string(v));
  return v;
}

Result<CameraCalibration> ParseOpenCvStorage(const cv::FileStorage& storage, const std::string& source) {
  const cv::FileNode root = storage.root();
  if (!root.isMap()) return InvalidArgumentError(source + ": expected a map of keys at the top level, got " + CvNodeKind(root));
  CameraCalibration out;
  Camera& cam = out.camera;
  HC_ASSIGN_OR_RETURN(cam.width, ReadCvPositiveInt(root, "image_width", source));
  HC_ASSIGN_OR_RETURN(cam.height, ReadCvPositiveInt(root, "image_height", source));

  const auto required = [&](const char* key) -> Result<Eigen::MatrixXd> {
    const cv::FileNode n = root[key];
    if (n.isNone()) return InvalidArgumentError(source + ": " + key + ": missing");
    return ReadCvMatrix(n, source + ": " + key);
  };

  HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd K, required("camera_matrix"));
  if (K.rows() != 3 || K.cols() != 3) {
    return InvalidArgumentError(source + ": camera_matrix: expected 3x3, got " + ShapeText(K.rows(), K.cols()));
  }
  cam.K = K;
  HC_RETURN_IF_ERROR(CheckIntrinsics(cam.K, source + ": camera_matrix"));

  // Absent distortion_coefficients means an ideal pinhole (OpenCV's own
  // convention for an empty distCoeffs).
  const cv::FileNode dist_node = root["distortion_coefficients"];
  if (!dist_node.isNone()) {
    const std::string where = source + ": distortion_coefficients";
    HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd D, ReadCvMatrix(dist_node, where));
    if (D.rows() != 1 && D.cols() != 1) {
      return InvalidArgumentError(where + ": expected a vector, got " + ShapeText(D.rows(), D.cols()));
    }
    std::vector<double> values(D.data(), D.data() + D.size());
    HC_ASSIGN_OR_RETURN(cam.distortion, DistortionFromValues(values, where));
  }

  HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd R, required("R"));
  Eigen::Matrix3d rotation;
  if (R.rows() == 3 && R.cols() == 3) {
    rotation = R;
  } else if (R.size() == 3 && (R.rows() == 1 || R.cols() == 1)) {
    rotation = RotationFromRodrigues(Eigen::Vector3d(R(0), R(1), R(2)));  // Rodrigues vector (cv::Rodrigues)
  } else {
    return InvalidArgumentError(source + ": R: expected 3x3 or a 3x1 Rodrigues vector, got " + ShapeText(R.rows(), R.cols()));
  }
  HC_ASSIGN_OR_RETURN(cam.cam_from_world.rotation, CheckRotation(rotation, source + ": R"));

  HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd T, required("T"));
  if (T.size() != 3 || (T.rows() != 1 && T.cols() != 1)) {
    return InvalidArgumentError(source + ": T: expected 3x1, got " + ShapeText(T.rows(), T.cols()));
  }
  cam.cam_from_world.translation = Eigen::Vector3d(T(0), T(1), T(2));

  const cv::FileNode id = root["camera_id"];
  if (!id.isNone()) {
    if (!id.isString()) return InvalidArgumentError(source + ": camera_id: expected a string, got " + CvNodeKind(id));
    out.id = id.string();
  }
  const Status valid = cam.Validate();
  if (!valid.ok()) return valid.WithContext(source);
  return out;
}

// ---------------------------------------------------------------- studio YAML (yaml-cpp)

std::string YamlKind(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "nothing";
    case YAML::NodeType::Scalar: return "'" + Printable(n.Scalar()) + "'";
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a map";
    default: return "nothing";
  }
}

Result<double> YamlNumber(const YAML::Node& n, const std::string& where) {
  if (!n.IsScalar()) return InvalidArgumentError(where + ": expected a number, got " + YamlKind(n));
  const auto v = ParseDouble(n.Scalar());
  if (!v) return InvalidArgumentError(where + ": expected a number, got " + YamlKind(n));
  if (!std::isfinite(*v)) return InvalidArgumentError(where + ": " + YamlKind(n) + " is not finite");
  return *v;
}

// A matrix as a sequence of equal-length rows, or one flat row of numbers.
Result<Eigen::MatrixXd> YamlMatrix(const YAML::Node& n, const std::string& where) {
  if (!n.IsSequence()) return InvalidArgumentError(where + ": expected a sequence of numbers or rows, got " + YamlKind(n));
  const size_t rows = n.size();
  if (rows == 0) return Eigen::MatrixXd(0, 0);
  const bool nested = n[0].IsSequence();
  const size_t cols = nested ? n[0].size() : rows;
  Eigen::MatrixXd m(nested ? rows : 1, cols);
  for (size_t r = 0; r < rows; ++r) {
    const std::string row_where = where + "[" + std::to_string(r) + "]";
    if (!nested) {
      HC_ASSIGN_OR_RETURN(m(0, r), YamlNumber(n[r], row_where));
      continue;
    }
    if (!n[r].IsSequence()) return InvalidArgumentError(row_where + ": expected a row (sequence), got " + YamlKind(n[r]));
    if (n[r].size() != cols) {
      return InvalidArgumentError(row_where + ": row has " + std::to_string(n[r].size()) + " numbers, row 0 has " +
                                  std::to_string(cols));
    }
    for (size_t c = 0; c < cols; ++c) {
      HC_ASSIGN_OR_RETURN(m(r, c), YamlNumber(n[r][c], row_where + "[" + std::to_string(c) + "]"));
    }
  }
  return m;
}

std::string MatrixShapeText(const Eigen::MatrixXd& m) {
  return m.rows() == 1 ? std::to_string(m.cols()) + " numbers" : ShapeText(m.rows(), m.cols());
}

Result<Eigen::Matrix3d> YamlMatrix3(const Eigen::MatrixXd& m, const std::string& where) {
  if (m.rows() == 3 && m.cols() == 3) return Eigen::Matrix3d(m);
  if (m.rows() == 1 && m.cols() == 9) return Eigen::Matrix3d(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data()));
  return InvalidArgumentError(where + ": expected 3x3 (or 9 numbers, row-major), got " + MatrixShapeText(m));
}

Result<int> YamlPositiveInt(const YAML::Node& parent, const std::string& key, const std::string& where) {
  const YAML::Node n = parent[key];
  if (!n.IsDefined() || n.IsNull()) return InvalidArgumentError(where + "." + key + ": missing");
  int v = 0;
  const std::string& s = n.IsScalar() ? n.Scalar() : std::string();
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (!n.IsScalar() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
    return InvalidArgumentError(where + "." + key + ": expected an integer, got " + YamlKind(n));
  }
  if (v <= 0) return InvalidArgumentError(where + "." + key + ": expected a positive integer, got " + std::to_string(v));
  return v;
}

Result<CameraCalibration> ParseStudioCamera(const YAML::Node& n, const std::string& where) {
  if (!n.IsMap()) return InvalidArgumentError(where + ": expected a map, got " + YamlKind(n));
  static const std::set<std::string> kKnown = {"id", "width", "height", "K", "distortion", "R", "t"};
  for (const auto& kv : n) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
    if (!kKnown.count(key)) {
      return InvalidArgumentError(where + ": unknown key '" + Printable(key) + "' (expected id, width, height, K, distortion, R, t)");
    }
  }
  CameraCalibration out;
  const YAML::Node id = n["id"];
  if (!id.IsDefined() || id.IsNull()) return InvalidArgumentError(where + ".id: missing");
  if (!id.IsScalar() || id.Scalar().empty()) return InvalidArgumentError(where + ".id: expected a name, got " + YamlKind(id));
  out.id = id.Scalar();
  Camera& cam = out.camera;
  HC_ASSIGN_OR_RETURN(cam.width, YamlPositiveInt(n, "width", where));
  HC_ASSIGN_OR_RETURN(cam.height, YamlPositiveInt(n, "height", where));

  const auto required = [&](const char* key) -> Result<Eigen::MatrixXd> {
    const YAML::Node v = n[key];
    if (!v.IsDefined() || v.IsNull()) return InvalidArgumentError(where + "." + key + ": missing");
    return YamlMatrix(v, where + "." + key);
  };
  {
    HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd K, required("K"));
    HC_ASSIGN_OR_RETURN(cam.K, YamlMatrix3(K, where + ".K"));
    HC_RETURN_IF_ERROR(CheckIntrinsics(cam.K, where + ".K"));
  }
  if (n["distortion"].IsDefined() && !n["distortion"].IsNull()) {
    HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd D, YamlMatrix(n["distortion"], where + ".distortion"));
    if (D.rows() > 1) {
      return InvalidArgumentError(where + ".distortion: expected a list of coefficients, got " + MatrixShapeText(D));
    }
    std::vector<double> values(D.data(), D.data() + D.size());
    HC_ASSIGN_OR_RETURN(cam.distortion, DistortionFromValues(values, where + ".distortion"));
  }
  {
    HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd R, required("R"));
    Eigen::Matrix3d rotation;
    if (R.rows() == 1 && R.cols() == 3) {
      rotation = RotationFromRodrigues(Eigen::Vector3d(R(0), R(1), R(2)));
    } else {
      auto r3 = YamlMatrix3(R, where + ".R");
      if (!r3.ok()) {
        return InvalidArgumentError(where + ".R: expected 3x3, 9 numbers or a Rodrigues vector of 3, got " + MatrixShapeText(R));
      }
      rotation = *r3;
    }
    HC_ASSIGN_OR_RETURN(cam.cam_from_world.rotation, CheckRotation(rotation, where + ".R"));
  }
  {
    HC_ASSIGN_OR_RETURN(const Eigen::MatrixXd t, required("t"));
    if (t.size() != 3 || t.rows() != 1) return InvalidArgumentError(where + ".t: expected 3 numbers, got " + MatrixShapeText(t));
    cam.cam_from_world.translation = Eigen::Vector3d(t(0), t(1), t(2));
  }
  const Status valid = cam.Validate();
  if (!valid.ok()) return valid.WithContext(where);
  return out;
}

// ---------------------------------------------------------------- detection

bool HasTopLevelKey(const std::string& text, const std::string& key) {
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line(text.data() + pos, end - pos);
    if (line.substr(0, key.size()) == key || (line.size() > key.size() + 2 && line[0] == '"' &&
                                              line.substr(1, key.size()) == key && line[key.size() + 1] == '"')) {
      size_t i = line[0] == '"' ? key.size() + 2 : key.size();
      while (i < line.size() && line[i] == ' ') ++i;
      if (i < line.size() && line[i] == ':') return true;
    }
    pos = end + 1;
  }
  return false;
}

CalibrationFormat DetectFromText(const std::string& text, const std::string& path) {
  if (HasTopLevelKey(text, "cameras")) return CalibrationFormat::kStudioYaml;
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos) {
    const std::string_view head(text.data() + first, text.size() - first);
    if (head.substr(0, 5) == "%YAML" || head.substr(0, 1) == "<" || head.substr(0, 1) == "{") {
      return CalibrationFormat::kOpenCvYaml;
    }
  }
  if (text.find("camera_matrix") != std::string::npos) return CalibrationFormat::kOpenCvYaml;
  const std::string ext = LowerExtension(path);
  if (ext == ".yaml" || ext == ".yml" || ext == ".xml" || ext == ".json") return CalibrationFormat::kOpenCvYaml;
  return CalibrationFormat::kProjectionText;
}

constexpr const char* kImageExtensions[] = {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff",
                                            ".PNG", ".JPG", ".JPEG"};

Status ReadCamerasFromText(const std::string& text, const std::string& path, CalibrationFormat format,
                           const CalibrationReadOptions& options, std::vector<CameraCalibration>* out);

}  // namespace

// ---------------------------------------------------------------- public API

const char* CalibrationFormatName(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kProjectionText: return "txt";
    case CalibrationFormat::kOpenCvYaml: return "yaml";
    case CalibrationFormat::kStudioYaml: return "studio";
  }
  return "unknown";
}

Result<CalibrationFormat> ParseCalibrationFormat(const std::string& name) {
  if (name == "txt") return CalibrationFormat::kProjectionText;
  if (name == "yaml" || name == "yml" || name == "opencv") return CalibrationFormat::kOpenCvYaml;
  if (name == "studio") return CalibrationFormat::kStudioYaml;
  return InvalidArgumentError("calibration format '" + Printable(name) + "' is not one of txt, yaml, studio");
}

Status CalibrationReadOptions::Validate() const {
  if (width < 0 || height < 0 || (width == 0) != (height == 0)) {
    return InvalidArgumentError("image size " + ShapeText(width, height) +
                                ": give both width and height (positive), or neither");
  }
  return Status::Ok();
}

Result<Eigen::Matrix<double, 3, 4>> ParseProjectionMatrixText(const std::string& text, const std::string& source) {
  if (IsBlank(text)) return InvalidArgumentError(source + ": empty file, expected 12 numbers (a 3x4 projection matrix)");
  std::vector<double> values;
  int line_number = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    ++line_number;
    const size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line(text.data() + pos, end - pos);
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i >= line.size()) break;
      size_t j = i;
      while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
      const std::string_view token = line.substr(i, j - i);
      const auto v = ParseDouble(token);
      if (!v) {
        return InvalidArgumentError(source + ": line " + std::to_string(line_number) + ": expected a number, got '" +
                                    Printable(token) + "'");
      }
      if (!std::isfinite(*v)) {
        return InvalidArgumentError(source + ": line " + std::to_string(line_number) + ": '" + Printable(token) +
                                    "' is not a finite number");
      }
      values.push_back(*v);
      i = j;
    }
    pos = end + 1;
  }
  if (values.size() != 12) {
    return InvalidArgumentError(source + ": " + std::to_string(values.size()) +
                                " numbers, expected 12 (a 3x4 projection matrix)");
  }
  Eigen::Matrix<double, 3, 4> P;
  for (int k = 0; k < 12; ++k) P(k / 4, k % 4) = values[k];
  return P;
}

Result<Eigen::Matrix<double, 3, 4>> ReadProjectionMatrixFile(const std::string& path) {
  HC_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  return ParseProjectionMatrixText(text, path);
}

Result<std::pair<int, int>> ReadImageSize(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return NotFoundError(path + ": no such image");
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return InvalidArgumentError(path + ": cannot decode image: " + e.err);
  }
  if (image.empty()) return InvalidArgumentError(path + ": not an image OpenCV can decode");
  return std::make_pair(image.cols, image.rows);
}

namespace {

// The size rule of CalibrationReadOptions, then the RQ decomposition of P.
Result<Camera> CameraFromProjectionText(const std::string& text, const std::string& path,
                                        const CalibrationReadOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  HC_ASSIGN_OR_RETURN(const auto P, ParseProjectionMatrixText(text, path));
  int width = options.width, height = options.height;
  if (width == 0 && !options.image_path.empty()) {
    HC_ASSIGN_OR_RETURN(const auto size, ReadImageSize(options.image_path));
    std::tie(width, height) = size;
  }
  if (width == 0 && options.look_beside) {
    for (const char* ext : kImageExtensions) {
      fs::path candidate = fs::path(path);
      candidate.replace_extension(ext);
      std::error_code ec;
      if (candidate.string() != path && fs::is_regular_file(candidate, ec)) {
        HC_ASSIGN_OR_RETURN(const auto size, ReadImageSize(candidate.string()));
        std::tie(width, height) = size;
        break;
      }
    }
  }
  auto camera = Camera::FromProjectionMatrix(P, width, height);
  if (!camera.ok()) return camera.status().WithContext(path);
  return camera;
}

}  // namespace

Result<Camera> ReadProjectionMatrixCamera(const std::string& path, const CalibrationReadOptions& options) {
  HC_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  return CameraFromProjectionText(text, path, options);
}

std::string FormatProjectionMatrixText(const Eigen::Matrix<double, 3, 4>& P) {
  std::string out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (c) out += ' ';
      out += ExactDouble(P(r, c));
    }
    out += "\n";
  }
  return out;
}

Status WriteProjectionMatrixFile(const std::string& path, const Camera& camera) {
  if (!camera.distortion.IsZero()) {
    return InvalidArgumentError(path + ": a projection-matrix file cannot hold lens distortion (k1 = " +
                                ExactDouble(camera.distortion.k1()) + "); write yaml or studio instead");
  }
  const Status valid = camera.Validate();
  // An unknown size is fine here (the format has none); anything else is not.
  if (!valid.ok() && !(camera.width == 0 && camera.height == 0)) return valid.WithContext(path);
  return WriteTextFile(path, FormatProjectionMatrixText(camera.ProjectionMatrix()));
}

Result<CameraCalibration> ParseOpenCvYaml(const std::string& text, const std::string& source) {
  if (IsBlank(text)) return InvalidArgumentError(source + ": empty file, expected OpenCV FileStorage YAML");
  // OpenCV only recognises YAML after a "%YAML" directive; hand-written files
  // often lack it, so supply one (and correct reported line numbers by one).
  std::string buffer;
  int line_offset = 0;
  const size_t first = text.find_first_not_of(" \t\r\n");
  const char c0 = text[first];
  if (text.compare(first, 5, "%YAML") != 0 && c0 != '<' && c0 != '{') {
    buffer = "%YAML:1.0\n" + text;
    line_offset = 1;
  } else {
    buffer = text;
  }
  try {
    cv::FileStorage storage(buffer, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!storage.isOpened()) return InvalidArgumentError(source + ": not an OpenCV FileStorage file");
    return ParseOpenCvStorage(storage, source);
  } catch (const cv::Exception& e) {
    return InvalidArgumentError(source + ": malformed YAML: " + DescribeCvException(e, line_offset));
  }
}

Result<CameraCalibration> ReadOpenCvYaml(const std::string& path) {
  HC_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  HC_ASSIGN_OR_RETURN(CameraCalibration cal, ParseOpenCvYaml(text, path));
  if (cal.id.empty()) cal.id = Stem(path);
  return cal;
}

Result<std::string> FormatOpenCvYaml(const Camera& camera, const std::string& id) {
  HC_RETURN_IF_ERROR(CheckWritable(camera, "an OpenCV YAML file"));
  try {
    cv::FileStorage storage(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!id.empty()) storage << "camera_id" << id;
    storage << "image_width" << camera.width << "image_height" << camera.height;
    cv::Mat K, R, T;
    cv::eigen2cv(camera.K, K);
    cv::eigen2cv(camera.cam_from_world.rotation, R);
    cv::eigen2cv(camera.cam_from_world.translation, T);
    const int n = camera.distortion.IsRational() ? 8 : 5;
    cv::Mat D(n, 1, CV_64F);
    for (int i = 0; i < n; ++i) D.at<double>(i, 0) = camera.distortion.coeffs[i];
    storage << "camera_matrix" << K << "distortion_coefficients" << D << "R" << R << "T" << T;
    return storage.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return InternalError("cannot format OpenCV YAML: " + e.err);
  }
}

Status WriteOpenCvYaml(const std::string& path, const Camera& camera, const std::string& id) {
  auto text = FormatOpenCvYaml(camera, id);
  if (!text.ok()) return text.status().WithContext(path);
  return WriteTextFile(path, *text);
}

Result<std::vector<CameraCalibration>> ParseStudioCalibration(const std::string& text, const std::string& source) {
  if (IsBlank(text)) return InvalidArgumentError(source + ": empty file, expected a studio calibration (cameras: ...)");
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    return InvalidArgumentError(source + ": line " + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    return InvalidArgumentError(source + ": malformed YAML: " + e.msg);
  }
  try {
    if (!root.IsMap()) return InvalidArgumentError(source + ": expected a map with key 'cameras', got " + YamlKind(root));
    const YAML::Node cameras = root["cameras"];
    if (!cameras.IsDefined() || cameras.IsNull()) return InvalidArgumentError(source + ": cameras: missing");
    if (!cameras.IsSequence()) return InvalidArgumentError(source + ": cameras: expected a sequence, got " + YamlKind(cameras));
    std::vector<CameraCalibration> out;
    std::map<std::string, size_t> seen;
    for (size_t i = 0; i < cameras.size(); ++i) {
      const std::string where = source + ": cameras[" + std::to_string(i) + "]";
      HC_ASSIGN_OR_RETURN(CameraCalibration cal, ParseStudioCamera(cameras[i], where));
      if (const auto it = seen.find(cal.id); it != seen.end()) {
        return InvalidArgumentError(where + ".id: '" + Printable(cal.id) + "' repeats cameras[" +
                                    std::to_string(it->second) + "]");
      }
      seen.emplace(cal.id, i);
      out.push_back(std::move(cal));
    }
    return out;
  } catch (const YAML::Exception& e) {
    // Defensive: yaml-cpp throws on some conversions we do not expect to reach.
    return InvalidArgumentError(source + ": " + e.msg);
  }
}

Result<std::vector<CameraCalibration>> ReadStudioCalibration(const std::string& path) {
  HC_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  return ParseStudioCalibration(text, path);
}

Result<std::string> FormatStudioCalibration(const std::vector<CameraCalibration>& cameras) {
  std::set<std::string> ids;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const std::string where = "cameras[" + std::to_string(i) + "]";
    if (cameras[i].id.empty()) return InvalidArgumentError(where + ".id: empty");
    if (!ids.insert(cameras[i].id).second) return InvalidArgumentError(where + ".id: '" + cameras[i].id + "' repeats");
    const Status ok = CheckWritable(cameras[i].camera, "a studio calibration");
    if (!ok.ok()) return ok.WithContext(where + " (" + cameras[i].id + ")");
  }
  const auto row = [](YAML::Emitter& e, const auto& values) {
    e << YAML::Flow << YAML::BeginSeq;
    for (Eigen::Index i = 0; i < values.size(); ++i) e << ExactDouble(values(i));
    e << YAML::EndSeq;
  };
  const auto matrix = [&](YAML::Emitter& e, const Eigen::Matrix3d& m) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int r = 0; r < 3; ++r) row(e, Eigen::Vector3d(m.row(r).transpose()));
    e << YAML::EndSeq;
  };
  YAML::Emitter e;
  e << YAML::Comment("hullcast studio calibration: K, OpenCV distortion, cam_from_world (R, t); pixels origin top-left");
  e << YAML::BeginMap << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const CameraCalibration& cal : cameras) {
    const Camera& c = cal.camera;
    e << YAML::BeginMap;
    e << YAML::Key << "id" << YAML::Value << YAML::DoubleQuoted << cal.id;
    e << YAML::Key << "width" << YAML::Value << c.width;
    e << YAML::Key << "height" << YAML::Value << c.height;
    e << YAML::Key << "K" << YAML::Value;
    matrix(e, c.K);
    e << YAML::Key << "distortion" << YAML::Value;
    const int n = c.distortion.IsZero() ? 0 : (c.distortion.IsRational() ? 8 : 5);
    row(e, Eigen::Map<const Eigen::VectorXd>(c.distortion.coeffs.data(), n));
    e << YAML::Key << "R" << YAML::Value;
    matrix(e, c.cam_from_world.rotation);
    e << YAML::Key << "t" << YAML::Value;
    row(e, c.cam_from_world.translation);
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  if (!e.good()) return InternalError("cannot format studio calibration: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

Status WriteStudioCalibration(const std::string& path, const std::vector<CameraCalibration>& cameras) {
  auto text = FormatStudioCalibration(cameras);
  if (!text.ok()) return text.status().WithContext(path);
  return WriteTextFile(path, *text);
}

Result<CalibrationFormat> DetectCalibrationFormat(const std::string& path) {
  HC_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  return DetectFromText(text, path);
}

namespace {

Status ReadCamerasFromText(const std::string& text, const std::string& path, CalibrationFormat format,
                           const CalibrationReadOptions& options, std::vector<CameraCalibration>* out) {
  switch (format) {
    case CalibrationFormat::kProjectionText: {
      HC_ASSIGN_OR_RETURN(Camera cam, CameraFromProjectionText(text, path, options));
      out->push_back({Stem(path), std::move(cam)});
      return Status::Ok();
    }
    case CalibrationFormat::kOpenCvYaml: {
      HC_ASSIGN_OR_RETURN(CameraCalibration cal, ParseOpenCvYaml(text, path));
      if (cal.id.empty()) cal.id = Stem(path);
      out->push_back(std::move(cal));
      return Status::Ok();
    }
    case CalibrationFormat::kStudioYaml: {
      HC_ASSIGN_OR_RETURN(*out, ParseStudioCalibration(text, path));
      return Status::Ok();
    }
  }
  return InternalError("unknown calibration format");
}

}  // namespace

Result<std::vector<CameraCalibration>> ReadCalibration(const std::string& path, const CalibrationReadOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  HC_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  std::vector<CameraCalibration> cameras;
  HC_RETURN_IF_ERROR(ReadCamerasFromText(text, path, DetectFromText(text, path), options, &cameras));
  return cameras;
}

Status WriteCalibration(const std::string& path, CalibrationFormat format,
                        const std::vector<CameraCalibration>& cameras) {
  if (cameras.empty()) return InvalidArgumentError(path + ": no cameras to write");
  if (format == CalibrationFormat::kStudioYaml) return WriteStudioCalibration(path, cameras);

  const auto write_one = [&](const std::string& file, const CameraCalibration& cal) {
    return format == CalibrationFormat::kProjectionText ? WriteProjectionMatrixFile(file, cal.camera)
                                                        : WriteOpenCvYaml(file, cal.camera, cal.id);
  };
  std::error_code ec;
  if (cameras.size() == 1 && !fs::is_directory(path, ec)) return write_one(path, cameras[0]);

  // One file per camera in the directory `path`.
  fs::create_directories(path, ec);
  if (ec) return IoError(path + ": cannot create directory: " + ec.message());
  std::set<std::string> ids;
  const std::string ext = format == CalibrationFormat::kProjectionText ? ".txt" : ".yaml";
  for (const CameraCalibration& cal : cameras) {
    if (cal.id.empty() || cal.id.find('/') != std::string::npos || cal.id == "." || cal.id == "..") {
      return InvalidArgumentError(path + ": camera id '" + Printable(cal.id) + "' is not usable as a file name");
    }
    if (!ids.insert(cal.id).second) return InvalidArgumentError(path + ": camera id '" + cal.id + "' repeats");
    HC_RETURN_IF_ERROR(write_one((fs::path(path) / (cal.id + ext)).string(), cal));
  }
  return Status::Ok();
}

}  // namespace hullcast
