// Calibration files: reading and writing cameras in the three formats the
// studio meets (DESIGN.md §5):
//
//  * projection-matrix text (".txt"): 12 numbers, a 3×4 P = K [R | t],
//    world → pixel, origin top-left, whitespace/newline separated, '#' starts a
//    comment (the Middlebury / dino-sparse convention). It carries no image size
//    and no distortion: the size comes from the caller or from an image beside it.
//  * OpenCV FileStorage YAML (".yaml"/".yml"; XML/JSON are read too): keys
//    camera_matrix, distortion_coefficients (4, 5 or 8), R (3×3, or a Rodrigues
//    vector 3×1 / 1×3), T, image_width, image_height; optional camera_id.
//  * studio calibration (YAML, read with yaml-cpp): every camera of the room by
//    id, the file a StudioConfig's `calibration` names:
//
//      cameras:
//        - id: cam00
//          width: 640
//          height: 480
//          K: [[fx, s, cx], [0, fy, cy], [0, 0, 1]]    # or 9 numbers, row-major
//          distortion: [k1, k2, p1, p2, k3]            # 0, 4, 5 or 8 numbers; optional
//          R: [[...], [...], [...]]                   # cam_from_world; or 3 numbers (Rodrigues)
//          t: [tx, ty, tz]
//
// Every failure is a Status (never an exception or abort) whose message names
// the file, the key or line, and the problem:
//   "cam3.yaml: camera_matrix: expected 3x3, got 3x2"
//   "camera0000.txt: line 2: expected a number, got 'abc'"
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/status.h"

namespace hullcast {

enum class CalibrationFormat {
  kProjectionText,  // "txt"
  kOpenCvYaml,      // "yaml"
  kStudioYaml,      // "studio"
};

// "txt", "yaml", "studio".
const char* CalibrationFormatName(CalibrationFormat format);
// Inverse of CalibrationFormatName; also accepts "yml" and "opencv".
Result<CalibrationFormat> ParseCalibrationFormat(const std::string& name);

// One camera of a calibration file. Single-camera formats take the id from the
// file stem ("camera0000") unless the file names one (OpenCV YAML camera_id).
struct CameraCalibration {
  std::string id;
  Camera camera;  // width = height = 0 when the file does not say (projection text)
};

// How to find the image size of a projection-matrix text file, in this order:
// an explicit size, the size of `image_path`, an image with the same stem beside
// the file (.png .jpg .jpeg .bmp .pgm .ppm .tif .tiff). Otherwise the size stays
// unknown (0×0): no size is ever guessed.
struct CalibrationReadOptions {
  int width = 0;   // > 0 together with height: the image size of txt inputs
  int height = 0;
  std::string image_path;         // an image or mask of this camera (size read from it)
  bool look_beside = true;        // search for "<stem>.<image extension>" beside the file

  Status Validate() const;
};

// ---- projection-matrix text ----
// `source` names the text in error messages.
Result<Eigen::Matrix<double, 3, 4>> ParseProjectionMatrixText(const std::string& text, const std::string& source);
Result<Eigen::Matrix<double, 3, 4>> ReadProjectionMatrixFile(const std::string& path);
// Reads P and decomposes it (Camera::FromProjectionMatrix); size per `options`.
Result<Camera> ReadProjectionMatrixCamera(const std::string& path, const CalibrationReadOptions& options = {});
// 3 lines of 4 numbers, 17 significant digits (exact round trip). Fails for a
// camera with distortion: the format cannot hold it.
std::string FormatProjectionMatrixText(const Eigen::Matrix<double, 3, 4>& P);
Status WriteProjectionMatrixFile(const std::string& path, const Camera& camera);

// Width and height of an image file (any format cv::imread reads).
Result<std::pair<int, int>> ReadImageSize(const std::string& path);

// ---- OpenCV FileStorage YAML ----
Result<CameraCalibration> ParseOpenCvYaml(const std::string& text, const std::string& source);
Result<CameraCalibration> ReadOpenCvYaml(const std::string& path);
// Needs a known image size. Writes camera_id when `id` is not empty.
Result<std::string> FormatOpenCvYaml(const Camera& camera, const std::string& id = "");
Status WriteOpenCvYaml(const std::string& path, const Camera& camera, const std::string& id = "");

// ---- studio calibration ----
Result<std::vector<CameraCalibration>> ParseStudioCalibration(const std::string& text, const std::string& source);
Result<std::vector<CameraCalibration>> ReadStudioCalibration(const std::string& path);
// Needs known image sizes and unique, non-empty ids.
Result<std::string> FormatStudioCalibration(const std::vector<CameraCalibration>& cameras);
Status WriteStudioCalibration(const std::string& path, const std::vector<CameraCalibration>& cameras);

// ---- any format ----
// From the content: a top-level `cameras:` key → studio; `camera_matrix` or an
// XML/JSON/YAML FileStorage header → OpenCV; otherwise by extension (.yaml, .yml,
// .xml, .json → OpenCV), else projection text.
Result<CalibrationFormat> DetectCalibrationFormat(const std::string& path);
// Reads every camera of a file of any format (one for txt / OpenCV YAML).
Result<std::vector<CameraCalibration>> ReadCalibration(const std::string& path,
                                                       const CalibrationReadOptions& options = {});
// Writes cameras in `format`. txt and OpenCV YAML hold one camera each: with
// several cameras `path` is a directory (created when missing) and each camera
// goes to "<path>/<id>.txt" or "<path>/<id>.yaml".
Status WriteCalibration(const std::string& path, CalibrationFormat format,
                        const std::vector<CameraCalibration>& cameras);

}  // namespace hullcast
