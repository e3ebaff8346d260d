#include "tests/unit/recon/recon_test_support.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "core/calibration_io.h"
#include "proto/convert.h"
#include "proto/messages.h"
#include "recon/contours.h"

namespace hullcast::recon::testing {

Result<std::vector<MaskedView>> LoadDinoSparse(const std::string& root) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(root) / ".." / "shared" / "data" / "dino-sparse";
  std::vector<std::string> cams, masks;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("camera", 0) == 0 && e.path().extension() == ".txt") cams.push_back(e.path().string());
    if (name.find("-mask.png") != std::string::npos) masks.push_back(e.path().string());
  }
  if (ec) return NotFoundError(dir.string() + ": " + ec.message());
  std::sort(cams.begin(), cams.end());
  std::sort(masks.begin(), masks.end());
  if (cams.empty() || cams.size() != masks.size()) return NotFoundError("dino-sparse: cameras and masks do not pair");
  std::vector<MaskedView> views;
  for (size_t i = 0; i < cams.size(); ++i) {
    MaskedView v;
    v.mask = cv::imread(masks[i], cv::IMREAD_GRAYSCALE);
    if (v.mask.empty()) return IoError(masks[i] + ": cannot read");
    CalibrationReadOptions opt;
    opt.width = v.mask.cols;
    opt.height = v.mask.rows;
    HC_ASSIGN_OR_RETURN(v.camera, ReadProjectionMatrixCamera(cams[i], opt));
    views.push_back(std::move(v));
  }
  return views;
}

cv::Mat RasterizeMesh(const TriangleMesh& mesh, const Camera& camera) {
  cv::Mat out(camera.height, camera.width, CV_8U, cv::Scalar(0));
  std::vector<Eigen::Vector2d> px(mesh.num_vertices());
  std::vector<double> depth(mesh.num_vertices());
  for (size_t i = 0; i < mesh.num_vertices(); ++i) {
    depth[i] = (camera.cam_from_world * mesh.positions[i]).z();
    const auto p = camera.Project(mesh.positions[i]);
    if (p) px[i] = *p;
  }
  auto fill = [&](Eigen::Vector2d a, Eigen::Vector2d b, Eigen::Vector2d c) {
    double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0) return;
    if (area < 0) std::swap(b, c);
    const int x0 = std::max(0, int(std::ceil(std::max(-1.0, std::min({a.x(), b.x(), c.x()})))));
    const int x1 = std::min(camera.width - 1, int(std::floor(std::min(double(camera.width), std::max({a.x(), b.x(), c.x()})))));
    const int y0 = std::max(0, int(std::ceil(std::max(-1.0, std::min({a.y(), b.y(), c.y()})))));
    const int y1 = std::min(camera.height - 1, int(std::floor(std::min(double(camera.height), std::max({a.y(), b.y(), c.y()})))));
    auto edge = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, double x, double y) {
      return (q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x());
    };
    for (int y = y0; y <= y1; ++y) {
      uint8_t* row = out.ptr<uint8_t>(y);
      for (int x = x0; x <= x1; ++x) {
        if (edge(a, b, x, y) >= 0 && edge(b, c, x, y) >= 0 && edge(c, a, x, y) >= 0) row[x] = 255;
      }
    }
  };
  // Hulls of cameras that constrain only what they see reach behind cameras:
  // a triangle crossing the camera plane is clipped at a near plane (its part
  // in front projects onto an unbounded region of the image plane).
  constexpr double kNear = 1e-4;
  for (const Triangle& t : mesh.faces) {
    const uint32_t v[3] = {t[0].value, t[1].value, t[2].value};
    if (depth[v[0]] > kNear && depth[v[1]] > kNear && depth[v[2]] > kNear) {
      fill(px[v[0]], px[v[1]], px[v[2]]);
      continue;
    }
    std::vector<Eigen::Vector3d> poly;  // Sutherland–Hodgman against depth >= kNear
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = v[k], j = v[(k + 1) % 3];
      if (depth[i] >= kNear) poly.push_back(mesh.positions[i]);
      if ((depth[i] >= kNear) != (depth[j] >= kNear)) {
        const double s = (kNear - depth[i]) / (depth[j] - depth[i]);
        poly.push_back(mesh.positions[i] + s * (mesh.positions[j] - mesh.positions[i]));
      }
    }
    std::vector<Eigen::Vector2d> q;
    for (const auto& X : poly) {
      const auto p = camera.Project(X);
      if (p) q.push_back(*p);
    }
    if (q.size() != poly.size()) continue;
    for (size_t k = 1; k + 1 < q.size(); ++k) fill(q[0], q[k], q[k + 1]);
  }
  return out;
}

MaskScore ScoreAgainstMask(const cv::Mat& raster, const cv::Mat& mask) {
  size_t inter = 0, uni = 0, r = 0, m = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t* a = raster.ptr<uint8_t>(y);
    const uint8_t* b = mask.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x) {
      const bool ra = a[x] > 127, mb = b[x] > 127;
      inter += ra && mb;
      uni += ra || mb;
      r += ra;
      m += mb;
    }
  }
  MaskScore s;
  s.iou = uni ? double(inter) / uni : 1.0;
  s.precision = r ? double(inter) / r : 1.0;
  s.recall = m ? double(inter) / m : 1.0;
  return s;
}

Result<v1::SilhouetteFrame> SilhouetteFrameOf(const std::string& camera_id, uint32_t camera_index,
                                              const Camera& camera, const cv::Mat& mask) {
  HC_ASSIGN_OR_RETURN(Contours contours, ExtractContours(mask));
  v1::SilhouetteFrame f;
  f.set_schema_version(proto::kSchemaVersion);
  f.set_camera_id(camera_id);
  f.set_camera_index(camera_index);
  f.set_width(static_cast<uint32_t>(camera.width));
  f.set_height(static_cast<uint32_t>(camera.height));
  proto::SilhouetteToProto(contours.silhouette, &f);
  return f;
}

}  // namespace hullcast::recon::testing
