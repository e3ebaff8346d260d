// Acceptance 1 of issue 3: `hullcast sim --out DIR --frames 60` in the default
// room writes the dataset; every frame's truth.ply, projected through the
// cameras' .txt matrices by an independent rasteriser (pixel-centre coverage of
// each triangle, no Embree), matches its mask with IoU >= 0.995 per camera;
// vertex count, order and connectivity are constant over the frames; every
// vertex has a part label; the .yaml calibration agrees with the .txt matrix;
// the globs of `hullcast reconstruct` pair exactly the matrices and the masks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "core/calibration_io.h"
#include "core/config.h"
#include "core/mesh_io.h"
#include "simulator/dataset.h"
#include "simulator/studio.h"
#include "tests/unit/simulator/scene_raster.h"

namespace hullcast::sim {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> Glob(const std::string& dir, const std::string& prefix, const std::string& ext) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && e.path().extension() == ext) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SimDatasetTest, CliDatasetMatchesIndependentRasteriser) {
  const fs::path dir = fs::temp_directory_path() / ("hullcast_sim_dataset_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string(HULLCAST_BINARY_DIR) + "/app/hullcast --log warn sim --out " + dir.string() +
                          " --frames 60 > " + (dir.string() + ".log") + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  // What the default room is: the embedded config's sim section.
  auto options = SimOptions::FromYaml(DefaultStudioConfig().sim, "default: sim");
  ASSERT_TRUE(options.ok()) << options.status().ToString();
  // `hullcast sim --out` ignores the default room's empty-stage opening (a --serve
  // feature), so the library studio it is compared with does too.
  options->empty_frames = 0;
  const int cameras = options->num_cameras;

  // `cam*.txt` matches only the matrices; `mask*.png` only the masks.
  const auto txt = Glob((dir / "cameras").string(), "cam", ".txt");
  ASSERT_EQ(static_cast<int>(txt.size()), cameras);
  std::vector<Eigen::Matrix<double, 3, 4>> P;
  for (int c = 0; c < cameras; ++c) {
    auto m = ReadProjectionMatrixFile(txt[c]);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    P.push_back(*m);
    auto yaml = ReadOpenCvYaml(fs::path(txt[c]).replace_extension(".yaml").string());
    ASSERT_TRUE(yaml.ok()) << yaml.status().ToString();
    Eigen::Matrix<double, 3, 4> from_yaml = yaml->camera.ProjectionMatrix();
    EXPECT_LT((from_yaml / from_yaml.norm() - *m / m->norm()).norm(), 1e-9) << txt[c];
    EXPECT_EQ(yaml->camera.width, options->width);
  }

  std::vector<Triangle> faces0;
  size_t vertices0 = 0;
  double worst = 1.0;
  for (int64_t f = 0; f < 60; ++f) {
    const std::string fdir = FrameDir(dir.string(), f);
    const auto masks = Glob(fdir, "mask", ".png");
    ASSERT_EQ(static_cast<int>(masks.size()), cameras) << fdir;
    ASSERT_EQ(static_cast<int>(Glob(fdir, "cam", ".png").size()), cameras) << fdir;
    auto mesh = ReadPly(fdir + "/truth.ply");
    ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
    ASSERT_TRUE(mesh->int_attributes.count("part")) << fdir;
    const auto& part = mesh->int_attributes.at("part");
    ASSERT_EQ(part.size(), mesh->num_vertices());
    for (int32_t p : part) ASSERT_TRUE((p >= 0 && p < 2 * kPartsPerActor) || p >= kFirstPropPart) << p;
    if (f == 0) {
      faces0 = mesh->faces;
      vertices0 = mesh->num_vertices();
      EXPECT_TRUE(AnalyzeTopology(*mesh).closed);
    } else {
      ASSERT_EQ(mesh->num_vertices(), vertices0) << "frame " << f;
      ASSERT_TRUE(mesh->faces == faces0) << "frame " << f;
    }
    std::ifstream parts(fdir + "/parts.json");
    std::stringstream ss;
    ss << parts.rdbuf();
    EXPECT_NE(ss.str().find("\"parts\""), std::string::npos);
    for (int c = 0; c < cameras; ++c) {
      const cv::Mat mask = cv::imread(masks[c], cv::IMREAD_GRAYSCALE);
      ASSERT_FALSE(mask.empty()) << masks[c];
      const cv::Mat ref = testing::RasteriseWithMatrix(*mesh, P[c], mask.cols, mask.rows);
      const double iou = testing::MaskIoU(ref, mask);
      worst = std::min(worst, iou);
      EXPECT_GE(iou, 0.995) << "frame " << f << " camera " << c;
      EXPECT_GT(cv::countNonZero(mask), 500) << "frame " << f << " camera " << c;
    }
  }
  std::printf("worst IoU over 60 frames x %d cameras: %.5f\n", cameras, worst);

  // The CLI and the library produce the same images (determinism across processes).
  auto studio = Studio::Create(*options);
  ASSERT_TRUE(studio.ok());
  auto frame = (*studio)->Render(37);
  ASSERT_TRUE(frame.ok());
  for (int c = 0; c < cameras; ++c) {
    cv::Mat bgr = cv::imread(FrameDir(dir.string(), 37) + "/" + (*studio)->camera_ids()[c] + ".png");
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    EXPECT_EQ(cv::norm(rgb, frame->views[c].rgb, cv::NORM_INF), 0) << c;
  }
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
}

}  // namespace
}  // namespace hullcast::sim
