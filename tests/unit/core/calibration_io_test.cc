#include "core/calibration_io.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>

namespace hullcast {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr const char* kDino = "../shared/data/dino-sparse";

std::string DinoCamera(int i) {
  char name[128];
  std::snprintf(name, sizeof(name), "%s/camera%04d.txt", kDino, i);
  return name;
}

// A fresh directory per test, removed afterwards.
class CalibrationIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("hullcast_calib_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Write(const std::string& name, const std::string& content) const {
    const std::string p = Path(name);
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  static std::string ReadAll(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  fs::path dir_;
};

Camera RandomCamera(std::mt19937& rng, bool rational) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  Camera c;
  c.width = 1280 + static_cast<int>(100 * u(rng));
  c.height = 960 + static_cast<int>(100 * u(rng));
  c.K << 1000 + 50 * u(rng), 0.3 * u(rng), 640 + 20 * u(rng), 0, 1005 + 50 * u(rng), 480 + 20 * u(rng), 0, 0, 1;
  c.distortion.coeffs = {-0.2 + 0.05 * u(rng), 0.1 * u(rng), 0.001 * u(rng), 0.001 * u(rng), 0.01 * u(rng), 0, 0, 0};
  if (rational) {
    c.distortion.coeffs[5] = 0.05 * u(rng);
    c.distortion.coeffs[6] = 0.02 * u(rng);
    c.distortion.coeffs[7] = 0.01 * u(rng);
  }
  c.cam_from_world.rotation = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  c.cam_from_world.translation = Eigen::Vector3d(u(rng), u(rng), 3 + u(rng));
  return c;
}

void ExpectSameCamera(const Camera& a, const Camera& b, double tol) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_LE((a.K - b.K).cwiseAbs().maxCoeff(), tol * b.K.norm());
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(a.distortion.coeffs[i], b.distortion.coeffs[i], tol) << "coeff " << i;
  EXPECT_LE((a.cam_from_world.rotation - b.cam_from_world.rotation).cwiseAbs().maxCoeff(), tol);
  EXPECT_LE((a.cam_from_world.translation - b.cam_from_world.translation).cwiseAbs().maxCoeff(),
            tol * (1 + b.cam_from_world.translation.norm()));
}

double RelativeDifferenceUpToScale(const Eigen::Matrix<double, 3, 4>& a, const Eigen::Matrix<double, 3, 4>& b) {
  const double alpha = a.cwiseProduct(b).sum() / a.squaredNorm();
  return (alpha * a - b).norm() / b.norm();
}

template <typename T>
void ExpectError(const Result<T>& r, const std::vector<std::string>& parts) {
  ASSERT_FALSE(r.ok()) << "expected an error containing '" << parts.front() << "'";
  for (const std::string& p : parts) EXPECT_THAT(r.status().message(), HasSubstr(p));
}
void ExpectError(const Status& s, const std::vector<std::string>& parts) {
  ASSERT_FALSE(s.ok()) << "expected an error containing '" << parts.front() << "'";
  for (const std::string& p : parts) EXPECT_THAT(s.message(), HasSubstr(p));
}

// ------------------------------------------------------------- acceptance: dino-sparse

TEST_F(CalibrationIoTest, AllDinoSparseMatricesDecomposeAndRoundTrip) {
  CalibrationReadOptions options;
  options.width = 640;
  options.height = 480;
  for (int i = 0; i < 16; ++i) {
    const std::string path = DinoCamera(i);
    const auto P = ReadProjectionMatrixFile(path);
    ASSERT_TRUE(P.ok()) << P.status().ToString();
    const auto cameras = ReadCalibration(path, options);
    ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
    ASSERT_EQ(cameras->size(), 1u);
    const CameraCalibration& cal = cameras->front();
    EXPECT_EQ(cal.id, fs::path(path).stem().string());
    EXPECT_TRUE(cal.camera.Validate().ok()) << cal.camera.Validate().ToString();
    EXPECT_GT(cal.camera.K(0, 0), 0);
    EXPECT_GT(cal.camera.K(1, 1), 0);
    EXPECT_NEAR(cal.camera.cam_from_world.rotation.determinant(), 1.0, 1e-12);
    EXPECT_LT(RelativeDifferenceUpToScale(cal.camera.ProjectionMatrix(), *P), 1e-9) << path;

    // And through our own text writer: K [R | t] written, read, decomposed again.
    const std::string out = Path("cam.txt");
    ASSERT_TRUE(WriteProjectionMatrixFile(out, cal.camera).ok());
    const auto again = ReadProjectionMatrixCamera(out, options);
    ASSERT_TRUE(again.ok()) << again.status().ToString();
    EXPECT_LT(RelativeDifferenceUpToScale(again->ProjectionMatrix(), *P), 1e-9) << path;
  }
}

TEST_F(CalibrationIoTest, TextSizeComesFromOptionsImageOrStaysUnknown) {
  // No size anywhere: unknown, never a guessed 640×480.
  const auto unknown = ReadProjectionMatrixCamera(DinoCamera(0));
  ASSERT_TRUE(unknown.ok()) << unknown.status().ToString();
  EXPECT_EQ(unknown->width, 0);
  EXPECT_EQ(unknown->height, 0);

  CalibrationReadOptions from_mask;
  from_mask.image_path = std::string(kDino) + "/dinoR0000-mask.png";
  const auto masked = ReadProjectionMatrixCamera(DinoCamera(0), from_mask);
  ASSERT_TRUE(masked.ok()) << masked.status().ToString();
  EXPECT_EQ(masked->width, 640);
  EXPECT_EQ(masked->height, 480);

  // An image with the same stem beside the file.
  const std::string txt = Path("view7.txt");
  fs::copy_file(DinoCamera(7), txt);
  ASSERT_TRUE(cv::imwrite(Path("view7.png"), cv::Mat(24, 32, CV_8UC1, cv::Scalar(0))));
  const auto beside = ReadProjectionMatrixCamera(txt);
  ASSERT_TRUE(beside.ok()) << beside.status().ToString();
  EXPECT_EQ(beside->width, 32);
  EXPECT_EQ(beside->height, 24);
  CalibrationReadOptions no_look;
  no_look.look_beside = false;
  EXPECT_EQ(ReadProjectionMatrixCamera(txt, no_look)->width, 0);

  CalibrationReadOptions half;
  half.width = 640;
  ExpectError(ReadProjectionMatrixCamera(txt, half), {"width and height"});
  CalibrationReadOptions bad_image;
  bad_image.image_path = Path("nope.png");
  ExpectError(ReadProjectionMatrixCamera(txt, bad_image), {"nope.png", "no such image"});
  const std::string not_image = Write("not_image.png", "hello");
  bad_image.image_path = not_image;
  ExpectError(ReadProjectionMatrixCamera(txt, bad_image), {"not_image.png", "not an image"});
}

// ------------------------------------------------------------- round trips

TEST_F(CalibrationIoTest, TextFormatIsExact) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  Eigen::Matrix<double, 3, 4> P;
  for (int k = 0; k < 12; ++k) P(k / 4, k % 4) = u(rng);
  const auto back = ParseProjectionMatrixText(FormatProjectionMatrixText(P), "mem");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, P);
  // Comments, blank lines, '+' signs, one number per line.
  const auto loose = ParseProjectionMatrixText("# P\n+1\n2 3\t4\n\n5 6 7 8 # row 2\n9 10 11 12\r\n", "mem");
  ASSERT_TRUE(loose.ok()) << loose.status().ToString();
  EXPECT_EQ((*loose)(2, 3), 12);
  EXPECT_EQ((*loose)(0, 0), 1);
}

TEST_F(CalibrationIoTest, OpenCvYamlRoundTripsExactly) {
  std::mt19937 rng(2);
  for (bool rational : {false, true}) {
    const Camera cam = RandomCamera(rng, rational);
    const std::string path = Path(rational ? "rational.yaml" : "plain.yaml");
    ASSERT_TRUE(WriteOpenCvYaml(path, cam, "cam07").ok());
    const std::string text = ReadAll(path);
    EXPECT_THAT(text, HasSubstr("camera_matrix"));
    EXPECT_THAT(text, HasSubstr("distortion_coefficients"));
    const auto back = ReadOpenCvYaml(path);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->id, "cam07");
    ExpectSameCamera(back->camera, cam, 0.0);
    EXPECT_EQ(back->camera.distortion.IsRational(), rational);
  }
  // Without an id the stem names the camera.
  const Camera cam = RandomCamera(rng, false);
  ASSERT_TRUE(WriteOpenCvYaml(Path("left.yml"), cam).ok());
  EXPECT_EQ(ReadOpenCvYaml(Path("left.yml"))->id, "left");
}

TEST_F(CalibrationIoTest, OpenCvYamlAcceptsRodriguesAndNoHeaderAndNoDistortion) {
  std::mt19937 rng(3);
  const Camera cam = RandomCamera(rng, false);
  cv::Mat R, rvec, K;
  cv::eigen2cv(cam.cam_from_world.rotation, R);
  cv::Rodrigues(R, rvec);
  cv::eigen2cv(cam.K, K);
  cv::FileStorage out(Path("rodrigues.yaml"), cv::FileStorage::WRITE);
  const Eigen::Vector3d& t = cam.cam_from_world.translation;
  out << "image_width" << cam.width << "image_height" << cam.height << "camera_matrix" << K << "R" << rvec << "T"
      << (cv::Mat_<double>(1, 3) << t.x(), t.y(), t.z());
  out.release();
  const auto back = ReadOpenCvYaml(Path("rodrigues.yaml"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_LT((back->camera.cam_from_world.rotation - cam.cam_from_world.rotation).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(back->camera.distortion.IsZero());
  EXPECT_LT((back->camera.cam_from_world.translation - t).norm(), 1e-15);

  // Hand-written, no %YAML directive, plain sequences, a rotation rounded to 6 digits.
  const std::string hand = Write("hand.yaml",
                                 "image_width: 640\nimage_height: 480\n"
                                 "camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n");
  ExpectError(ReadOpenCvYaml(hand), {"hand.yaml", "camera_matrix: expected 3x3, got 1x9"});
  const std::string hand2 = Write("hand2.yaml",
                                  "image_width: 640\nimage_height: 480\n"
                                  "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                                  "  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
                                  "distortion_coefficients: [-0.1, 0.01, 0, 0]\n"
                                  "R: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: f\n"
                                  "  data: [0.866025, -0.5, 0, 0.5, 0.866025, 0, 0, 0, 1]\n"
                                  "T: [0, 0, 2]\n");
  const auto h = ReadOpenCvYaml(hand2);
  ASSERT_TRUE(h.ok()) << h.status().ToString();
  EXPECT_NEAR(h->camera.distortion.k1(), -0.1, 0);
  EXPECT_NEAR(h->camera.cam_from_world.rotation.determinant(), 1.0, 1e-14);
  EXPECT_NEAR(h->camera.cam_from_world.rotation(0, 0), std::sqrt(3.0) / 2, 1e-6);
}

TEST_F(CalibrationIoTest, StudioRoundTripsExactly) {
  std::mt19937 rng(4);
  std::vector<CameraCalibration> cams;
  for (int i = 0; i < 6; ++i) {
    CameraCalibration c{"cam0" + std::to_string(i), RandomCamera(rng, i % 3 == 2)};
    if (i == 4) c.camera.distortion = Distortion{};
    cams.push_back(c);
  }
  cams[5].id = "room: north #2";  // ids needing YAML quoting survive
  const std::string path = Path("studio.yaml");
  ASSERT_TRUE(WriteStudioCalibration(path, cams).ok());
  const auto back = ReadStudioCalibration(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->size(), cams.size());
  for (size_t i = 0; i < cams.size(); ++i) {
    EXPECT_EQ((*back)[i].id, cams[i].id);
    ExpectSameCamera((*back)[i].camera, cams[i].camera, 0.0);
  }
  const auto generic = ReadCalibration(path);
  ASSERT_TRUE(generic.ok());
  EXPECT_EQ(generic->size(), cams.size());
  EXPECT_EQ(*DetectCalibrationFormat(path), CalibrationFormat::kStudioYaml);
}

TEST_F(CalibrationIoTest, StudioAcceptsFlatMatricesAndRodrigues) {
  const std::string path = Write("flat.yaml",
                                 "# written by hand\ncameras:\n"
                                 "  - id: a\n    width: 640\n    height: 480\n"
                                 "    K: [500, 0, 320, 0, 510, 240, 0, 0, 1]\n"
                                 "    R: [0, 0, 1.5707963267948966]\n    t: [0, 0, 3]\n");
  const auto cams = ReadStudioCalibration(path);
  ASSERT_TRUE(cams.ok()) << cams.status().ToString();
  ASSERT_EQ(cams->size(), 1u);
  EXPECT_EQ((*cams)[0].camera.K(1, 1), 510);
  EXPECT_NEAR((*cams)[0].camera.cam_from_world.rotation(1, 0), 1.0, 1e-15);
  EXPECT_TRUE((*cams)[0].camera.distortion.IsZero());
}

TEST_F(CalibrationIoTest, TxtYamlStudioChainKeepsTheCameras) {
  CalibrationReadOptions options;
  options.width = 640;
  options.height = 480;
  std::vector<CameraCalibration> dino;
  for (int i = 0; i < 16; ++i) {
    auto c = ReadCalibration(DinoCamera(i), options);
    ASSERT_TRUE(c.ok());
    dino.push_back(c->front());
  }
  // txt → yaml (a directory of 16 files) → studio → txt (a directory) → back.
  ASSERT_TRUE(WriteCalibration(Path("yaml"), CalibrationFormat::kOpenCvYaml, dino).ok());
  std::vector<CameraCalibration> from_yaml;
  for (const auto& c : dino) {
    const std::string p = Path("yaml/" + c.id + ".yaml");
    EXPECT_EQ(*DetectCalibrationFormat(p), CalibrationFormat::kOpenCvYaml);
    auto r = ReadCalibration(p);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    from_yaml.push_back(r->front());
  }
  ASSERT_TRUE(WriteCalibration(Path("studio.yaml"), CalibrationFormat::kStudioYaml, from_yaml).ok());
  const auto studio = ReadCalibration(Path("studio.yaml"));
  ASSERT_TRUE(studio.ok()) << studio.status().ToString();
  ASSERT_TRUE(WriteCalibration(Path("txt"), CalibrationFormat::kProjectionText, *studio).ok());
  for (size_t i = 0; i < dino.size(); ++i) {
    EXPECT_EQ((*studio)[i].id, dino[i].id);
    const std::string p = Path("txt/" + dino[i].id + ".txt");
    EXPECT_EQ(*DetectCalibrationFormat(p), CalibrationFormat::kProjectionText);
    auto r = ReadCalibration(p, options);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ExpectSameCamera(r->front().camera, dino[i].camera, 1e-12);
    EXPECT_LT(RelativeDifferenceUpToScale(r->front().camera.ProjectionMatrix(), *ReadProjectionMatrixFile(DinoCamera(i))),
              1e-9);
  }
}

// ------------------------------------------------------------- writing errors

TEST_F(CalibrationIoTest, WritersRefuseWhatTheFormatCannotHold) {
  auto unknown_size = ReadProjectionMatrixCamera(DinoCamera(0));
  ASSERT_TRUE(unknown_size.ok());
  ExpectError(WriteOpenCvYaml(Path("x.yaml"), *unknown_size), {"x.yaml", "image size is unknown"});
  ExpectError(WriteStudioCalibration(Path("s.yaml"), {{"c0", *unknown_size}}), {"s.yaml", "cameras[0]", "image size"});
  // The text format has no size, so an unknown size is fine there.
  EXPECT_TRUE(WriteProjectionMatrixFile(Path("ok.txt"), *unknown_size).ok());

  std::mt19937 rng(5);
  const Camera distorted = RandomCamera(rng, false);
  ExpectError(WriteProjectionMatrixFile(Path("d.txt"), distorted), {"d.txt", "distortion"});
  ExpectError(WriteStudioCalibration(Path("dup.yaml"), {{"a", distorted}, {"a", distorted}}), {"repeats"});
  ExpectError(WriteStudioCalibration(Path("noid.yaml"), {{"", distorted}}), {"id"});
  ExpectError(WriteOpenCvYaml(Path("no/such/dir/x.yaml"), distorted), {"no/such/dir/x.yaml", "cannot open"});
  ExpectError(WriteCalibration(Path("e.yaml"), CalibrationFormat::kOpenCvYaml, {}), {"no cameras"});
  Camera bad = distorted;
  bad.K(0, 0) = -1;
  ExpectError(WriteOpenCvYaml(Path("bad.yaml"), bad), {"bad.yaml", "focal"});
}

// ------------------------------------------------------------- broken files

TEST_F(CalibrationIoTest, BrokenTextFilesNameFileLineAndProblem) {
  const std::string nonnumeric = Write("camera0000.txt", "1 2 3 4\n5 abc 7 8\n9 10 11 12\n");
  ExpectError(ReadCalibration(nonnumeric), {"camera0000.txt: line 2: expected a number, got 'abc'"});
  const std::string eleven = Write("eleven.txt", "1 2 3 4\n5 6 7 8\n9 10 11\n");
  ExpectError(ReadCalibration(eleven), {"eleven.txt: 11 numbers, expected 12"});
  const std::string thirteen = Write("thirteen.txt", "1 2 3 4\n5 6 7 8\n9 10 11 12 13\n");
  ExpectError(ReadCalibration(thirteen), {"thirteen.txt: 13 numbers, expected 12"});
  const std::string empty = Write("empty.txt", "");
  ExpectError(ReadCalibration(empty), {"empty.txt: empty file"});
  const std::string blank = Write("blank.txt", " \n\t\n");
  ExpectError(ReadCalibration(blank), {"blank.txt: empty file"});
  const std::string nan = Write("nan.txt", "1 2 3 4\n5 6 nan 8\n9 10 11 12\n");
  ExpectError(ReadCalibration(nan), {"nan.txt: line 2: 'nan' is not a finite number"});
  const std::string suffix = Write("suffix.txt", "1 2 3 4\n5 6 7 8\n9 10 11 12x\n");
  ExpectError(ReadCalibration(suffix), {"suffix.txt: line 3: expected a number, got '12x'"});
  const std::string binary = Write("binary.txt", std::string("\x7f" "ELF\x02\x01\x01\0\0\0", 10));
  ExpectError(ReadCalibration(binary), {"binary.txt: line 1: expected a number, got '\\x7fELF"});
  const std::string singular = Write("singular.txt", "1 0 0 0\n0 1 0 0\n0 0 0 1\n");
  ExpectError(ReadCalibration(singular), {"singular.txt", "singular"});
  const auto missing = ReadCalibration(Path("missing.txt"));
  ExpectError(missing, {"missing.txt", "no such file"});
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  ExpectError(ReadCalibration(dir_.string()), {"is a directory"});

  // Every truncation of a real file fails cleanly with the count, except the whole file.
  const std::string real = ReadAll(DinoCamera(3));
  for (size_t n = 0; n + 1 < real.size(); ++n) {
    const std::string cut = Write("cut.txt", real.substr(0, n));
    const auto r = ReadProjectionMatrixFile(cut);
    if (r.ok()) {
      // Cutting only the trailing newline or a last digit still leaves 12 numbers.
      EXPECT_GE(n, real.find_last_of(' ')) << n;
      continue;
    }
    EXPECT_THAT(r.status().message(), StartsWith(cut + ": ")) << n;
  }
}

std::string OpenCvCamera(const std::string& K_rows_cols_data, const std::string& extra = "") {
  return "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
         "camera_matrix: !!opencv-matrix\n" + K_rows_cols_data +
         "distortion_coefficients: !!opencv-matrix\n  rows: 5\n  cols: 1\n  dt: d\n  data: [0, 0, 0, 0, 0]\n" + extra;
}

TEST_F(CalibrationIoTest, BrokenOpenCvYamlNamesFileKeyAndProblem) {
  const std::string good_K = "  rows: 3\n  cols: 3\n  dt: d\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n";
  const std::string good_RT =
      "R: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
      "T: !!opencv-matrix\n  rows: 3\n  cols: 1\n  dt: d\n  data: [0, 0, 1]\n";
  ASSERT_TRUE(ReadOpenCvYaml(Write("good.yaml", OpenCvCamera(good_K, good_RT))).ok());

  const std::string k32 = Write("cam3.yaml", OpenCvCamera("  rows: 3\n  cols: 2\n  dt: d\n  data: [1, 2, 3, 4, 5, 6]\n", good_RT));
  ExpectError(ReadCalibration(k32), {"cam3.yaml: camera_matrix: expected 3x3, got 3x2"});

  for (const std::string key : {"image_width", "image_height", "camera_matrix", "R", "T"}) {
    std::string text = OpenCvCamera(good_K, good_RT);
    // Rename the key so it is missing.
    const size_t at = text.find("\n" + key + ":");
    ASSERT_NE(at, std::string::npos) << key;
    text.replace(at + 1, key.size(), "unused_" + key);
    const std::string p = Write("missing_" + key + ".yaml", text);
    ExpectError(ReadCalibration(p), {"missing_" + key + ".yaml: " + key + ": missing"});
  }

  const std::string d6 = Write("d6.yaml", "%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n" +
                                              good_K + "distortion_coefficients: [1, 2, 3, 4, 5, 6]\n" + good_RT);
  ExpectError(ReadCalibration(d6), {"d6.yaml: distortion_coefficients: expected 4, 5 or 8 coefficients", "got 6"});
  const std::string r22 = Write("r22.yaml", OpenCvCamera(good_K,
      "R: !!opencv-matrix\n  rows: 2\n  cols: 2\n  dt: d\n  data: [1, 0, 0, 1]\nT: [0, 0, 1]\n"));
  ExpectError(ReadCalibration(r22), {"r22.yaml: R: expected 3x3 or a 3x1 Rodrigues vector, got 2x2"});
  const std::string notrot = Write("notrot.yaml", OpenCvCamera(good_K,
      "R: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [2, 0, 0, 0, 1, 0, 0, 0, 1]\nT: [0, 0, 1]\n"));
  ExpectError(ReadCalibration(notrot), {"notrot.yaml: R: not a rotation"});
  const std::string mirror = Write("mirror.yaml", OpenCvCamera(good_K,
      "R: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [-1, 0, 0, 0, 1, 0, 0, 0, 1]\nT: [0, 0, 1]\n"));
  ExpectError(ReadCalibration(mirror), {"mirror.yaml: R: det = -1, not a right-handed rotation"});
  const std::string t2 = Write("t2.yaml", OpenCvCamera(good_K,
      "R: [0, 0, 0]\nT: !!opencv-matrix\n  rows: 2\n  cols: 1\n  dt: d\n  data: [0, 1]\n"));
  ExpectError(ReadCalibration(t2), {"t2.yaml: T: expected 3x1, got 2x1"});
  const std::string width = Write("width.yaml", "%YAML:1.0\nimage_width: abc\nimage_height: 480\n");
  ExpectError(ReadCalibration(width), {"width.yaml: image_width: expected an integer, got the string 'abc'"});
  const std::string negative = Write("negative.yaml", "%YAML:1.0\nimage_width: -3\nimage_height: 480\n");
  ExpectError(ReadCalibration(negative), {"negative.yaml: image_width: expected a positive integer, got -3"});
  const std::string kstr = Write("kstr.yaml", "%YAML:1.0\nimage_width: 3\nimage_height: 480\ncamera_matrix: hello\n");
  ExpectError(ReadCalibration(kstr), {"kstr.yaml: camera_matrix: expected an !!opencv-matrix", "'hello'"});
  const std::string kdata = Write("kdata.yaml", OpenCvCamera("  rows: 3\n  cols: 3\n  dt: d\n  data: [1, 2, 3]\n", good_RT));
  ExpectError(ReadCalibration(kdata), {"kdata.yaml: camera_matrix: malformed matrix"});
  const std::string kfocal = Write("kfocal.yaml", OpenCvCamera(
      "  rows: 3\n  cols: 3\n  dt: d\n  data: [-500, 0, 320, 0, 500, 240, 0, 0, 1]\n", good_RT));
  ExpectError(ReadCalibration(kfocal), {"kfocal.yaml: camera_matrix: focal lengths must be positive"});
  const std::string malformed = Write("malformed.yaml", "image_width: 640\ncamera_matrix: [1, 2, 3\n");
  ExpectError(ReadCalibration(malformed), {"malformed.yaml: malformed YAML: line 2"});
  const std::string empty = Write("empty.yaml", "");
  ExpectError(ReadCalibration(empty), {"empty.yaml: empty file"});
  const std::string binary = Write("binary.yaml", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  ExpectError(ReadCalibration(binary), {"binary.yaml: "});
  const auto missing = ReadOpenCvYaml(Path("missing.yaml"));
  ExpectError(missing, {"missing.yaml: no such file"});
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);

  // Every prefix of a real file: an error naming the file, never an exception.
  std::mt19937 rng(6);
  ASSERT_TRUE(WriteOpenCvYaml(Path("full.yaml"), RandomCamera(rng, true), "c").ok());
  const std::string full = ReadAll(Path("full.yaml"));
  for (size_t n = 0; n < full.size(); n += 5) {
    const std::string cut = Write("cut.yaml", full.substr(0, n));
    const auto r = ReadCalibration(cut);
    if (!r.ok()) {
      EXPECT_THAT(r.status().message(), StartsWith(cut + ": ")) << n;
    }
  }
}

TEST_F(CalibrationIoTest, BrokenStudioFilesNameFileKeyAndProblem) {
  const std::string cam0 =
      "  - id: cam00\n    width: 640\n    height: 480\n    K: [[500, 0, 320], [0, 500, 240], [0, 0, 1]]\n"
      "    distortion: [0, 0, 0, 0, 0]\n    R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n    t: [0, 0, 1]\n";
  ASSERT_TRUE(ReadStudioCalibration(Write("good.yaml", "cameras:\n" + cam0)).ok());
  const auto variant = [&](const std::string& from, const std::string& to) {
    std::string text = "cameras:\n" + cam0 + cam0;
    const size_t second = text.rfind("  - id: cam00");
    text.replace(second, 13, "  - id: cam01");
    const size_t at = text.find(from, second);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    return text;
  };
  const auto check = [&](const std::string& name, const std::string& text, const std::string& expected) {
    const std::string p = Write(name, text);
    ExpectError(ReadStudioCalibration(p), {name + ": " + expected});
  };
  check("k32.yaml", variant("[[500, 0, 320], [0, 500, 240], [0, 0, 1]]", "[[500, 0], [0, 500], [0, 0]]"),
        "cameras[1].K: expected 3x3 (or 9 numbers, row-major), got 3x2");
  check("ragged.yaml", variant("[[500, 0, 320], [0, 500, 240]", "[[500, 0, 320], [0, 500]"),
        "cameras[1].K[1]: row has 2 numbers, row 0 has 3");
  check("text.yaml", variant("t: [0, 0, 1]", "t: [0, abc, 1]"), "cameras[1].t[1]: expected a number, got 'abc'");
  check("t2.yaml", variant("t: [0, 0, 1]", "t: [0, 1]"), "cameras[1].t: expected 3 numbers, got 2 numbers");
  check("dup.yaml", variant("id: cam01", "id: cam00"), "cameras[1].id: 'cam00' repeats cameras[0]");
  check("noid.yaml", variant("id: cam01\n    ", ""), "cameras[1].id: missing");
  check("width.yaml", variant("    width: 640\n", ""), "cameras[1].width: missing");
  check("height.yaml", variant("height: 480", "height: tall"), "cameras[1].height: expected an integer, got 'tall'");
  check("unknown.yaml", variant("distortion:", "distorsion:"), "cameras[1]: unknown key 'distorsion'");
  check("dist.yaml", variant("distortion: [0, 0, 0, 0, 0]", "distortion: [0, 0, 0]"),
        "cameras[1].distortion: expected 4, 5 or 8 coefficients");
  check("rot.yaml", variant("R: [[1, 0, 0]", "R: [[1, 0.5, 0]"), "cameras[1].R: not a rotation");
  check("r2.yaml", variant("R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "R: [1, 2]"),
        "cameras[1].R: expected 3x3, 9 numbers or a Rodrigues vector of 3, got 2 numbers");
  check("kmap.yaml", variant("K: [[500, 0, 320], [0, 500, 240], [0, 0, 1]]", "K: {a: 1}"),
        "cameras[1].K: expected a sequence of numbers or rows, got a map");
  check("nocams.yaml", "room: x\n", "cameras: missing");
  check("camsmap.yaml", "cameras: {a: 1}\n", "cameras: expected a sequence, got a map");
  check("scalar.yaml", "cameras\n", "expected a map with key 'cameras'");
  check("malformed.yaml", "cameras:\n  - id: [a\n  - id: b\n", "line ");
  check("empty.yaml", "", "empty file");
  check("binary.yaml", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16), "");
  const auto missing = ReadStudioCalibration(Path("missing.yaml"));
  ExpectError(missing, {"missing.yaml: no such file"});
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);

  // Every prefix of a real file: an error naming the file, or (at a camera
  // boundary) fewer cameras, never an exception.
  std::mt19937 rng(7);
  std::vector<CameraCalibration> cams = {{"a", RandomCamera(rng, false)}, {"b", RandomCamera(rng, true)}};
  ASSERT_TRUE(WriteStudioCalibration(Path("full.yaml"), cams).ok());
  const std::string full = ReadAll(Path("full.yaml"));
  for (size_t n = 0; n < full.size(); ++n) {
    const std::string cut = Path("cut.yaml");
    const auto r = ParseStudioCalibration(full.substr(0, n), cut);
    if (r.ok()) {
      EXPECT_LE(r->size(), cams.size()) << n;
    } else {
      EXPECT_THAT(r.status().message(), StartsWith(cut + ": ")) << n;
    }
  }
}

// Random bytes and random mutations of valid files: every parser returns a
// Status naming the source, none throws or aborts.
TEST_F(CalibrationIoTest, RandomInputNeverThrows) {
  std::mt19937 rng(8);
  std::vector<std::string> seeds;
  ASSERT_TRUE(WriteOpenCvYaml(Path("seed.yaml"), RandomCamera(rng, true), "s").ok());
  seeds.push_back(ReadAll(Path("seed.yaml")));
  ASSERT_TRUE(WriteStudioCalibration(Path("seed_studio.yaml"), {{"s", RandomCamera(rng, false)}}).ok());
  seeds.push_back(ReadAll(Path("seed_studio.yaml")));
  seeds.push_back(ReadAll(DinoCamera(0)));
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 300; ++trial) {
    std::string text;
    if (trial % 3 == 0) {
      text.resize(std::uniform_int_distribution<size_t>(0, 400)(rng));
      for (char& c : text) c = static_cast<char>(byte(rng));
    } else {
      text = seeds[trial % seeds.size()];
      const int mutations = 1 + trial % 5;
      for (int m = 0; m < mutations && !text.empty(); ++m) {
        text[std::uniform_int_distribution<size_t>(0, text.size() - 1)(rng)] = static_cast<char>(byte(rng));
      }
    }
    for (const char* name : {"fuzz.txt", "fuzz.yaml"}) {
      const std::string p = Write(name, text);
      std::vector<CameraCalibration> cams;
      EXPECT_NO_THROW({
        const auto r = ReadCalibration(p);
        if (!r.ok()) {
          EXPECT_THAT(r.status().message(), StartsWith(p + ": ")) << trial;
        } else {
          for (const auto& c : *r) EXPECT_TRUE(c.camera.width == 0 || c.camera.Validate().ok());
        }
      }) << trial;
    }
    EXPECT_NO_THROW((void)ParseStudioCalibration(text, "mem"));
    EXPECT_NO_THROW((void)ParseOpenCvYaml(text, "mem"));
    EXPECT_NO_THROW((void)ParseProjectionMatrixText(text, "mem"));
  }
}

TEST_F(CalibrationIoTest, FormatNamesAndDetection) {
  EXPECT_EQ(*ParseCalibrationFormat("txt"), CalibrationFormat::kProjectionText);
  EXPECT_EQ(*ParseCalibrationFormat("yaml"), CalibrationFormat::kOpenCvYaml);
  EXPECT_EQ(*ParseCalibrationFormat("studio"), CalibrationFormat::kStudioYaml);
  ExpectError(ParseCalibrationFormat("xml"), {"'xml' is not one of txt, yaml, studio"});
  for (auto f : {CalibrationFormat::kProjectionText, CalibrationFormat::kOpenCvYaml, CalibrationFormat::kStudioYaml}) {
    EXPECT_EQ(*ParseCalibrationFormat(CalibrationFormatName(f)), f);
  }
  EXPECT_EQ(*DetectCalibrationFormat(DinoCamera(0)), CalibrationFormat::kProjectionText);
  EXPECT_EQ(*DetectCalibrationFormat(Write("a.calib", "%YAML:1.0\nimage_width: 3\n")), CalibrationFormat::kOpenCvYaml);
  EXPECT_EQ(*DetectCalibrationFormat(Write("b.txt", "camera_matrix: 1\n")), CalibrationFormat::kOpenCvYaml);
  EXPECT_EQ(*DetectCalibrationFormat(Write("c.yml", "\n")), CalibrationFormat::kOpenCvYaml);
  EXPECT_EQ(*DetectCalibrationFormat(Write("d.dat", "# x\ncameras:\n  - id: a\n")), CalibrationFormat::kStudioYaml);
  EXPECT_EQ(DetectCalibrationFormat(Path("none")).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace hullcast
