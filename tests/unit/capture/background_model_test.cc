#include "capture/background_model.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "capture/silhouette.h"
#include "tests/unit/capture/synthetic_scene.h"

namespace hullcast::capture {
namespace {

using testing::IoU;
using testing::RenderScene;
using testing::SceneParams;

ImageView View(const cv::Mat& m) { return {m.data, m.cols, m.rows, m.channels(), m.step[0]}; }

// Learns from `n` empty-stage frames with different noise seeds.
BackgroundModel LearnEmpty(SceneParams p, const BackgroundOptions& o, int n = 16) {
  std::vector<cv::Mat> frames;
  std::vector<ImageView> views;
  p.person = false;
  for (int i = 0; i < n; ++i) {
    p.seed = 1000 + i;
    cv::Mat rgb, truth;
    RenderScene(p, &rgb, &truth);
    frames.push_back(rgb);
  }
  for (const auto& f : frames) views.push_back(View(f));
  auto m = BackgroundModel::Learn(views, o);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::move(m).value();
}

cv::Mat CleanMask(const BackgroundModel& model, const cv::Mat& rgb, SilhouetteResult* res = nullptr) {
  SilhouetteExtractor ex;
  SilhouetteResult local;
  cv::Mat mask;
  const Status st = ex.Process(model, View(rgb), &mask, res ? res : &local);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return mask;
}

TEST(BackgroundModelTest, ShadowStaysBackground) {
  SceneParams p;
  const BackgroundModel model = LearnEmpty(p, {});
  p.seed = 7;
  cv::Mat rgb, truth;
  RenderScene(p, &rgb, &truth);
  cv::Mat raw;
  ASSERT_TRUE(model.Subtract(View(rgb), &raw).ok());
  // The shadow region (darkened backdrop, not the person) is almost all background.
  SceneParams no_shadow = p;
  no_shadow.shadow = 1.0;
  cv::Mat lit, t2;
  RenderScene(no_shadow, &lit, &t2);
  cv::Mat diff;
  cv::absdiff(rgb, lit, diff);
  cv::Mat shadow_region;
  cv::cvtColor(diff, shadow_region, cv::COLOR_RGB2GRAY);
  shadow_region = (shadow_region > 15) & ~truth;
  const int shadow_px = cv::countNonZero(shadow_region);
  ASSERT_GT(shadow_px, 5000);
  EXPECT_LT(cv::countNonZero(raw & shadow_region), shadow_px / 100);
  // Classify calls those pixels shadows.
  cv::Mat labels;
  ASSERT_TRUE(model.Classify(View(rgb), &labels).ok());
  EXPECT_GT(cv::countNonZero((labels == static_cast<int>(PixelClass::kShadow)) & shadow_region), shadow_px * 9 / 10);
  const cv::Mat mask = CleanMask(model, rgb);
  EXPECT_GE(IoU(mask, truth), 0.97);
  // Without the shadow test (every darker pixel foreground) the shadow would be caught.
  BackgroundOptions strict;
  strict.min_brightness = 0.95;
  BackgroundModel strict_model = model;
  ASSERT_TRUE(strict_model.SetOptions(strict).ok());
  EXPECT_LT(IoU(CleanMask(strict_model, rgb), truth), 0.9);
}

TEST(BackgroundModelTest, BrighterSameChromaIsHighlightAndBackground) {
  SceneParams p;
  const BackgroundModel model = LearnEmpty(p, {});
  p.person = false;
  p.seed = 5;
  p.light = {1.25, 1.25, 1.25};
  cv::Mat rgb, truth, raw, labels;
  RenderScene(p, &rgb, &truth);
  ASSERT_TRUE(model.Subtract(View(rgb), &raw).ok());
  // Only noise where the spread learnt from 16 frames came out low; cleanup removes it.
  EXPECT_LT(cv::countNonZero(raw), static_cast<int>(rgb.total() / 200));
  EXPECT_EQ(cv::countNonZero(CleanMask(model, rgb)), 0);
  ASSERT_TRUE(model.Classify(View(rgb), &labels).ok());
  EXPECT_GT(cv::countNonZero(labels == static_cast<int>(PixelClass::kHighlight)), static_cast<int>(rgb.total() * 9 / 10));
  // Far brighter than max_brightness is foreground.
  p.light = {1, 1, 1};
  p.backdrop = {30, 120, 45};  // keep 1.9x inside 8 bits
  BackgroundModel dim = LearnEmpty(p, {}, 8);
  p.light = {1.9, 1.9, 1.9};
  RenderScene(p, &rgb, &truth);
  ASSERT_TRUE(dim.Subtract(View(rgb), &raw).ok());
  EXPECT_GT(cv::countNonZero(raw), static_cast<int>(rgb.total() * 9 / 10));
}

TEST(BackgroundModelTest, ChromaKeyModeWithShadowAndSpill) {
  SceneParams p;
  p.spill = 0.15;
  BackgroundOptions o;
  o.mode = BackgroundMode::kChromaKey;
  const BackgroundModel model = LearnEmpty(p, o);
  // The learnt key is the backdrop's median colour.
  const auto key = model.key_rgb();
  EXPECT_NEAR(key[1], 160, 20);
  EXPECT_LT(key[0], key[1]);
  p.seed = 9;
  cv::Mat rgb, truth;
  RenderScene(p, &rgb, &truth);
  EXPECT_GE(IoU(CleanMask(model, rgb), truth), 0.97);
  // A key given explicitly works the same; a key of another hue keys nothing out.
  BackgroundOptions given = o;
  given.key_rgb = {40, 170, 60};
  BackgroundModel m2 = model;
  ASSERT_TRUE(m2.SetOptions(given).ok());
  EXPECT_GE(IoU(CleanMask(m2, rgb), truth), 0.97);
  BackgroundOptions blue = o;
  blue.key_rgb = {30, 40, 200};
  ASSERT_TRUE(m2.SetOptions(blue).ok());
  cv::Mat all;
  ASSERT_TRUE(m2.Subtract(View(rgb), &all).ok());
  EXPECT_GT(cv::countNonZero(all), rgb.total() * 9 / 10);
  // Despill neutralises the green tint on the actor and leaves the backdrop alone.
  cv::Mat clean;
  ASSERT_TRUE(Despill(View(rgb), truth, model.key_rgb(), &clean).ok());
  const cv::Scalar before = cv::mean(rgb, truth), after = cv::mean(clean, truth);
  EXPECT_LT(after[1] - (after[0] + after[2]) / 2, before[1] - (before[0] + before[2]) / 2);
  EXPECT_EQ(cv::norm(rgb, clean, cv::NORM_L1, ~truth), 0.0);
}

TEST(BackgroundModelTest, CombinedMode) {
  SceneParams p;
  BackgroundOptions o;
  o.mode = BackgroundMode::kCombined;
  const BackgroundModel model = LearnEmpty(p, o);
  p.seed = 11;
  cv::Mat rgb, truth;
  RenderScene(p, &rgb, &truth);
  EXPECT_GE(IoU(CleanMask(model, rgb), truth), 0.97);
}

TEST(BackgroundModelTest, AdaptsToSlowLightingDriftOutsideTheSilhouette) {
  SceneParams p;
  BackgroundOptions o;
  o.adaptation_rate = 0.1;
  o.adaptation_rows = 160;  // a third of the image per update
  BackgroundModel adaptive = LearnEmpty(p, o);
  const BackgroundModel frozen = adaptive;
  // Warmer light creeping in over 150 frames while the actor stands still.
  cv::Mat rgb, truth;
  for (int i = 0; i <= 150; ++i) {
    const double t = i / 150.0;
    p.light = {1 + 0.25 * t, 1.0, 1 - 0.25 * t};
    p.seed = 100 + i;
    RenderScene(p, &rgb, &truth);
    const cv::Mat mask = CleanMask(adaptive, rgb);
    ASSERT_TRUE(adaptive.Adapt(View(rgb), mask).ok());
  }
  const cv::Mat adapted_mask = CleanMask(adaptive, rgb);
  const cv::Mat frozen_mask = CleanMask(frozen, rgb);
  EXPECT_GE(IoU(adapted_mask, truth), 0.97);
  EXPECT_LT(IoU(frozen_mask, truth), 0.8);  // the drift alone breaks a frozen model
  // The actor was not absorbed: its pixels keep the empty stage's colour in the model.
  const cv::Mat mean = adaptive.MeanImage();
  const cv::Scalar under = cv::mean(mean, truth);
  EXPECT_GT(under[1], 120);  // still green, not the shirt's or skin's colour
  EXPECT_EQ(adaptive.summary().updates, 151);
}

TEST(BackgroundModelTest, LearnsAroundExcludedForeground) {
  // Learning frames with the actor walking; its (grown) true mask is excluded.
  SceneParams p;
  p.shadow = 1.0;
  std::vector<cv::Mat> frames, exclude;
  std::vector<ImageView> views;
  for (int i = 0; i < 12; ++i) {
    p.seed = 400 + i;
    p.position = 0.15 + 0.7 * i / 11.0;
    cv::Mat rgb, truth, grown;
    RenderScene(p, &rgb, &truth);
    cv::dilate(truth, grown, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));
    frames.push_back(rgb);
    exclude.push_back(grown);
  }
  for (const auto& f : frames) views.push_back(View(f));
  auto model = BackgroundModel::Learn(views, exclude, {});
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  p.position = 0.5;
  p.shadow = 0.5;
  p.seed = 999;
  cv::Mat rgb, truth;
  RenderScene(p, &rgb, &truth);
  EXPECT_GE(IoU(CleanMask(*model, rgb), truth), 0.97);
  // Without the exclusion the actor is part of the "background".
  auto naive = BackgroundModel::Learn(views, {});
  ASSERT_TRUE(naive.ok());
  EXPECT_LT(IoU(CleanMask(*naive, rgb), truth), IoU(CleanMask(*model, rgb), truth));
  // Mask count or size mismatches are errors.
  EXPECT_FALSE(BackgroundModel::Learn(views, std::vector<cv::Mat>(exclude.begin(), exclude.end() - 1), {}).ok());
  exclude[3] = cv::Mat::zeros(10, 10, CV_8UC1);
  EXPECT_FALSE(BackgroundModel::Learn(views, exclude, {}).ok());
}

TEST(BackgroundModelTest, SaveLoadRoundTrip) {
  SceneParams p;
  const BackgroundModel model = LearnEmpty(p, {}, 8);
  const std::string path = ::testing::TempDir() + "/bg_roundtrip.hcbg";
  ASSERT_TRUE(model.Save(path).ok());
  auto loaded = BackgroundModel::Load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->width(), model.width());
  EXPECT_EQ(loaded->height(), model.height());
  EXPECT_EQ(loaded->channels(), 3);
  EXPECT_EQ(loaded->key_rgb(), model.key_rgb());
  EXPECT_EQ(loaded->summary().frames_learnt, 8);
  EXPECT_EQ(loaded->summary().learnt_wall_ns, model.summary().learnt_wall_ns);
  EXPECT_GT(model.summary().learnt_wall_ns, 0);
  EXPECT_EQ(cv::norm(loaded->MeanImage(), model.MeanImage(), cv::NORM_INF), 0.0);
  cv::Mat rgb, truth, a, b;
  p.seed = 3;
  RenderScene(p, &rgb, &truth);
  ASSERT_TRUE(model.Subtract(View(rgb), &a).ok());
  ASSERT_TRUE(loaded->Subtract(View(rgb), &b).ok());
  EXPECT_EQ(cv::countNonZero(a != b), 0);
  std::filesystem::remove(path);
}

std::vector<char> ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void WriteAll(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(BackgroundModelTest, CorruptFilesAreErrorsNamingTheFileAndProblem) {
  SceneParams p;
  p.width = 64;
  p.height = 48;
  const BackgroundModel model = LearnEmpty(p, {}, 4);
  const std::string dir = ::testing::TempDir();
  const std::string good = dir + "/bg_good.hcbg";
  ASSERT_TRUE(model.Save(good).ok());
  const std::vector<char> bytes = ReadAll(good);
  ASSERT_EQ(bytes.size(), 48u + 64 * 48 * 5 * 4 + 8);

  auto expect_error = [&](const std::vector<char>& data, StatusCode code, const std::string& what) {
    const std::string path = dir + "/bg_bad.hcbg";
    WriteAll(path, data);
    auto r = BackgroundModel::Load(path);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_EQ(r.status().code(), code) << r.status().ToString();
    EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().ToString();
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().ToString();
  };
  // Truncated inside the header and inside the data.
  expect_error(std::vector<char>(bytes.begin(), bytes.begin() + 20), StatusCode::kDataLoss, "truncated");
  expect_error(std::vector<char>(bytes.begin(), bytes.end() - 100), StatusCode::kDataLoss, "truncated");
  // Wrong magic.
  auto magic = bytes;
  magic[0] = 'X';
  expect_error(magic, StatusCode::kInvalidArgument, "wrong magic");
  // Wrong size: trailing bytes, or a header whose size does not match the data.
  auto trailing = bytes;
  trailing.push_back(0);
  expect_error(trailing, StatusCode::kDataLoss, "wrong size");
  auto resized = bytes;
  resized[12] = 65;  // width 64 → 65
  expect_error(resized, StatusCode::kDataLoss, "wrong size");
  auto version = bytes;
  version[8] = 9;
  expect_error(version, StatusCode::kInvalidArgument, "version");
  // A flipped byte in the statistics.
  auto flipped = bytes;
  flipped[48 + 1000] ^= 0x40;
  expect_error(flipped, StatusCode::kDataLoss, "checksum");
  // Missing file.
  auto missing = BackgroundModel::Load(dir + "/does_not_exist.hcbg");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("does_not_exist.hcbg"), std::string::npos);
}

TEST(BackgroundModelTest, BadInputIsAnError) {
  SceneParams p;
  p.width = 80;
  p.height = 60;
  const BackgroundModel model = LearnEmpty(p, {}, 4);
  BitMask bits;
  // Zero-size image.
  EXPECT_EQ(model.Subtract(ImageView{}, &bits).code(), StatusCode::kInvalidArgument);
  // Wrong channel count.
  cv::Mat grey(60, 80, CV_8UC1, cv::Scalar(100));
  EXPECT_EQ(model.Subtract(View(grey), &bits).code(), StatusCode::kInvalidArgument);
  // Size mismatch with the model.
  cv::Mat big(61, 80, CV_8UC3, cv::Scalar(40, 170, 60));
  const Status st = model.Subtract(View(big), &bits);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("80x61"), std::string::npos) << st.ToString();
  cv::Mat labels;
  EXPECT_FALSE(model.Classify(View(big), &labels).ok());
  BackgroundModel copy = model;
  EXPECT_FALSE(copy.Adapt(View(big), cv::Mat::zeros(61, 80, CV_8UC1)).ok());
  cv::Mat ok_img(60, 80, CV_8UC3, cv::Scalar(40, 170, 60));
  EXPECT_FALSE(copy.Adapt(View(ok_img), cv::Mat::zeros(60, 81, CV_8UC1)).ok());
  // Empty model.
  EXPECT_EQ(BackgroundModel().Subtract(View(ok_img), &bits).code(), StatusCode::kFailedPrecondition);
  EXPECT_FALSE(BackgroundModel().Save(::testing::TempDir() + "/empty.hcbg").ok());
  // Learning: too few frames, mixed sizes, 4 channels, bad options.
  EXPECT_FALSE(BackgroundModel::Learn({View(ok_img)}, {}).ok());
  EXPECT_FALSE(BackgroundModel::Learn({View(ok_img), View(big)}, {}).ok());
  cv::Mat rgba(60, 80, CV_8UC4, cv::Scalar::all(1));
  EXPECT_FALSE(BackgroundModel::Learn({View(rgba), View(rgba)}, {}).ok());
  BackgroundOptions bad;
  bad.chroma_threshold = -1;
  EXPECT_FALSE(BackgroundModel::Learn({View(ok_img), View(ok_img)}, bad).ok());
  bad = {};
  bad.min_brightness = 1.2;
  EXPECT_FALSE(bad.Validate().ok());
  bad = {};
  bad.key_max_angle_deg = 95;
  EXPECT_FALSE(bad.Validate().ok());
  EXPECT_TRUE(BackgroundOptions{}.Validate().ok());
}

TEST(BackgroundModelTest, Avx2KernelMatchesScalarKernel) {
  BackgroundModel::ForceScalarKernel(false);
  if (std::string(BackgroundModel::KernelName()) != "avx2") GTEST_SKIP() << "this CPU has no AVX2+FMA";
  // An odd width exercises the kernels' tails.
  SceneParams p;
  p.width = 651;
  p.height = 97;
  for (BackgroundMode mode : {BackgroundMode::kStatistical, BackgroundMode::kChromaKey, BackgroundMode::kCombined}) {
    BackgroundOptions o;
    o.mode = mode;
    const BackgroundModel model = LearnEmpty(p, o, 6);
    p.seed = 21;
    p.noise_sigma = 6;  // plenty of pixels near the thresholds
    cv::Mat rgb, truth;
    RenderScene(p, &rgb, &truth);
    BitMask fast, slow;
    ASSERT_TRUE(model.Subtract(View(rgb), &fast).ok());
    BackgroundModel::ForceScalarKernel(true);
    EXPECT_STREQ(BackgroundModel::KernelName(), "scalar");
    ASSERT_TRUE(model.Subtract(View(rgb), &slow).ok());
    BackgroundModel::ForceScalarKernel(false);
    int64_t differ = 0;
    for (size_t i = 0; i < fast.words.size(); ++i) differ += std::popcount(fast.words[i] ^ slow.words[i]);
    // Only FMA rounding at the exact threshold may differ.
    EXPECT_LE(differ, 3) << BackgroundModeName(mode);
    EXPECT_GT(fast.CountOnes(), 1000);
  }
}

TEST(BackgroundModelTest, Mono8) {
  SceneParams p;
  std::vector<cv::Mat> frames;
  std::vector<ImageView> views;
  for (int i = 0; i < 8; ++i) {
    SceneParams e = p;
    e.person = false;
    e.seed = 50 + i;
    cv::Mat rgb, t, g;
    RenderScene(e, &rgb, &t);
    cv::cvtColor(rgb, g, cv::COLOR_RGB2GRAY);
    frames.push_back(g);
  }
  for (auto& f : frames) views.push_back(View(f));
  BackgroundOptions o;
  o.mono_shadows = false;
  auto model = BackgroundModel::Learn(views, o);
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  EXPECT_EQ(model->channels(), 1);
  cv::Mat rgb, truth, grey;
  p.seed = 77;
  p.shadow = 1.0;
  RenderScene(p, &rgb, &truth);
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  EXPECT_GE(IoU(CleanMask(*model, grey), truth), 0.97);
  // With shadow suppression a darkened backdrop stays background; in grey levels a
  // shadow and a darker object look alike, so only the brighter face and the very
  // dark hair remain (that is what chroma is for).
  o.mono_shadows = true;
  ASSERT_TRUE(model->SetOptions(o).ok());
  p.shadow = 0.5;
  RenderScene(p, &rgb, &truth);
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  const cv::Mat mask = CleanMask(*model, grey);
  EXPECT_EQ(cv::countNonZero(mask & ~truth), 0);
  EXPECT_GT(cv::countNonZero(mask), 2000);
}

}  // namespace
}  // namespace hullcast::capture
