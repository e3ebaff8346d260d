#include "tests/unit/recon/recon_test_support.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "core/calibration_io.h"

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
  std::vector<uint8_t> ok(mesh.num_vertices(), 0);
  for (size_t i = 0; i < mesh.num_vertices(); ++i) {
    const auto p = camera.Project(mesh.positions[i]);
    if (p) {
      px[i] = *p;
      ok[i] = 1;
    }
  }
  for (const Triangle& t : mesh.faces) {
    if (!ok[t[0].value] || !ok[t[1].value] || !ok[t[2].value]) continue;
    Eigen::Vector2d a = px[t[0].value], b = px[t[1].value], c = px[t[2].value];
    double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0) continue;
    if (area < 0) std::swap(b, c);
    const int x0 = std::max(0, int(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(camera.width - 1, int(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, int(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(camera.height - 1, int(std::floor(std::max({a.y(), b.y(), c.y()}))));
    auto edge = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, double x, double y) {
      return (q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x());
    };
    for (int y = y0; y <= y1; ++y) {
      uint8_t* row = out.ptr<uint8_t>(y);
      for (int x = x0; x <= x1; ++x) {
        if (edge(a, b, x, y) >= 0 && edge(b, c, x, y) >= 0 && edge(c, a, x, y) >= 0) row[x] = 255;
      }
    }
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

}  // namespace hullcast::recon::testing
