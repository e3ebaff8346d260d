// Runs the built `hullcast calib` on dino-sparse and checks what it prints and
// writes against the library's own reading of the same files.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/calibration_io.h"

namespace hullcast {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

CliRun Hullcast(const std::string& args) {
  const std::string command = std::string(HULLCAST_BINARY_DIR "/app/hullcast ") + args + " 2>&1";
  CliRun run;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) run.output.append(buf.data(), n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// The numbers on the line that starts with `label` (after the label).
std::vector<double> NumbersOnLine(const std::string& output, const std::string& label) {
  std::istringstream lines(output);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind("  " + label + " ", 0) != 0) continue;
    std::vector<double> v;
    std::istringstream words(line.substr(label.size() + 2));
    std::string w;
    while (words >> w) {
      char* end = nullptr;
      const double d = std::strtod(w.c_str(), &end);
      if (end != w.c_str() && *end == '\0') v.push_back(d);
    }
    return v;
  }
  return {};
}

class CalibCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hullcast_calib_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

constexpr const char* kCam0 = "../shared/data/dino-sparse/camera0000.txt";

TEST_F(CalibCliTest, ShowPrintsKRtAndCentre) {
  const CliRun run = Hullcast(std::string("calib show ") + kCam0);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto cam = ReadProjectionMatrixCamera(kCam0);
  ASSERT_TRUE(cam.ok());
  EXPECT_THAT(run.output, HasSubstr("camera0000"));
  EXPECT_THAT(run.output, HasSubstr("size        unknown"));
  const auto k = NumbersOnLine(run.output, "K");
  ASSERT_EQ(k.size(), 3u) << run.output;
  EXPECT_NEAR(k[0], cam->K(0, 0), 1e-6 * cam->K(0, 0));
  EXPECT_NEAR(k[2], cam->K(0, 2), 1e-6 * cam->K(0, 2));
  const auto r = NumbersOnLine(run.output, "R");
  ASSERT_EQ(r.size(), 3u) << run.output;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r[i], cam->cam_from_world.rotation(0, i), 1e-9);
  const auto t = NumbersOnLine(run.output, "t");
  ASSERT_EQ(t.size(), 3u) << run.output;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(t[i], cam->cam_from_world.translation(i), 1e-9);
  const auto c = NumbersOnLine(run.output, "centre");
  ASSERT_EQ(c.size(), 3u) << run.output;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c[i], cam->Center()(i), 1e-9);

  const CliRun sized = Hullcast(std::string("calib show --width 640 --height 480 ") + kCam0);
  EXPECT_EQ(sized.exit_code, 0);
  EXPECT_THAT(sized.output, HasSubstr("size        640 x 480"));
}

TEST_F(CalibCliTest, ShowReportsBrokenFilesAndGoesOn) {
  const CliRun run = Hullcast(std::string("calib show ") + (dir_ / "missing.txt").string() + " " + kCam0);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.output, HasSubstr("missing.txt: no such file"));
  EXPECT_THAT(run.output, HasSubstr("centre"));
}

TEST_F(CalibCliTest, ConvertBetweenFormats) {
  const std::string inputs = "../shared/data/dino-sparse/camera0000.txt ../shared/data/dino-sparse/camera0005.txt";
  const std::string studio = (dir_ / "studio.yaml").string();
  // YAML needs the image size, which txt files do not carry.
  const CliRun unsized = Hullcast("calib convert " + inputs + " --to studio --out " + studio);
  EXPECT_EQ(unsized.exit_code, 1);
  EXPECT_THAT(unsized.output, HasSubstr("--width"));

  const CliRun run = Hullcast("calib convert " + inputs + " --to studio --out " + studio + " --width 640 --height 480");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto cams = ReadStudioCalibration(studio);
  ASSERT_TRUE(cams.ok()) << cams.status().ToString();
  ASSERT_EQ(cams->size(), 2u);
  EXPECT_EQ((*cams)[1].id, "camera0005");
  EXPECT_EQ((*cams)[1].camera.width, 640);

  const std::string txt_dir = (dir_ / "txt").string();
  const CliRun back = Hullcast("calib convert " + studio + " --to txt --out " + txt_dir);
  ASSERT_EQ(back.exit_code, 0) << back.output;
  const auto P = ReadProjectionMatrixFile(txt_dir + "/camera0005.txt");
  const auto P0 = ReadProjectionMatrixFile("../shared/data/dino-sparse/camera0005.txt");
  ASSERT_TRUE(P.ok() && P0.ok());
  const double alpha = P->cwiseProduct(*P0).sum() / P->squaredNorm();
  EXPECT_LT((alpha * *P - *P0).norm() / P0->norm(), 1e-9);

  const CliRun bad = Hullcast("calib convert " + studio + " --to xml --out x");
  EXPECT_NE(bad.exit_code, 0);
}

}  // namespace
}  // namespace hullcast
