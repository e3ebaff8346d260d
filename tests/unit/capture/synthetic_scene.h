// A deterministic synthetic studio frame for the capture tests and the background
// benchmark: a green backdrop lit with a gradient, a "person" made of ellipses
// (skin, shirt, trousers, dark hair, arms that close a loop = a hole in the
// silhouette), its cast shadow (the backdrop darkened by a factor, same chroma),
// and Gaussian sensor noise from a seeded generator.
#pragma once

#include <cmath>
#include <cstdint>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace hullcast::capture::testing {

struct SceneParams {
  int width = 640;
  int height = 480;
  bool person = true;
  double position = 0.5;        // horizontal position of the person, fraction of the width
  double shadow = 0.5;          // brightness of the backdrop inside the cast shadow (1 = none)
  double noise_sigma = 2.0;     // grey levels per channel
  cv::Vec3d light = {1, 1, 1};  // per-channel lighting gain (drift tests)
  cv::Vec3b backdrop = {40, 170, 60};
  double spill = 0.0;           // fraction of green spill added to the person's skin and shirt
  uint64_t seed = 1;
};

// Renders RGB (CV_8UC3, R G B order) and the true mask (CV_8UC1, 0/255).
inline void RenderScene(const SceneParams& p, cv::Mat* rgb, cv::Mat* truth) {
  const int w = p.width, h = p.height;
  const double s = h / 480.0;  // geometry scales with the image height
  cv::Mat img(h, w, CV_32FC3);
  for (int y = 0; y < h; ++y) {
    // Top lit more than the floor, a little left–right falloff.
    const double gy = 1.05 - 0.2 * y / h;
    auto* row = img.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      const double gx = 1.0 - 0.08 * std::abs(x - w / 2.0) / w;
      for (int c = 0; c < 3; ++c) row[x][c] = static_cast<float>(p.backdrop[c] * gy * gx);
    }
  }
  cv::Mat mask = cv::Mat::zeros(h, w, CV_8UC1);
  if (p.person) {
    const int cx = static_cast<int>(p.position * w);
    const cv::Point c(cx, static_cast<int>(250 * s));
    // Cast shadow on the backdrop: an offset, sheared copy of the body, darker, same chroma.
    cv::Mat shadow = cv::Mat::zeros(h, w, CV_8UC1);
    cv::ellipse(shadow, cv::Point(cx + static_cast<int>(110 * s), static_cast<int>(300 * s)),
                cv::Size(static_cast<int>(60 * s), static_cast<int>(150 * s)), 25, 0, 360, 255, -1);
    cv::ellipse(shadow, cv::Point(cx + static_cast<int>(40 * s), static_cast<int>(440 * s)),
                cv::Size(static_cast<int>(130 * s), static_cast<int>(25 * s)), 0, 0, 360, 255, -1);
    for (int y = 0; y < h; ++y) {
      auto* row = img.ptr<cv::Vec3f>(y);
      const uint8_t* m = shadow.ptr<uint8_t>(y);
      for (int x = 0; x < w; ++x)
        if (m[x]) row[x] *= static_cast<float>(p.shadow);
    }
    auto part = [&](cv::Point centre, cv::Size axes, double angle, cv::Vec3b colour, double spill) {
      cv::Mat m = cv::Mat::zeros(h, w, CV_8UC1);
      cv::ellipse(m, centre, axes, angle, 0, 360, 255, -1);
      const cv::Vec3f col(colour[0] * (1 - spill) + p.backdrop[0] * spill,
                          colour[1] * (1 - spill) + p.backdrop[1] * spill,
                          colour[2] * (1 - spill) + p.backdrop[2] * spill);
      img.setTo(col, m);
      mask.setTo(255, m);
    };
    auto S = [&](double v) { return static_cast<int>(v * s); };
    const cv::Point body(c.x, c.y);
    part({body.x, body.y + S(110)}, {S(38), S(95)}, 0, {30, 40, 120}, 0);            // trousers
    part(body, {S(45), S(80)}, 0, {180, 40, 40}, p.spill);                            // shirt
    part({body.x, body.y - S(110)}, {S(28), S(34)}, 0, {205, 150, 120}, p.spill);     // face
    part({body.x, body.y - S(132)}, {S(30), S(16)}, 0, {35, 25, 20}, 0);              // hair
    // Left arm: a loop on the hip (an annulus → a hole in the silhouette).
    cv::Mat ring = cv::Mat::zeros(h, w, CV_8UC1);
    cv::ellipse(ring, {body.x - S(70), body.y + S(10)}, {S(40), S(55)}, 0, 0, 360, 255, S(16));
    img.setTo(cv::Vec3f(205 * (1 - p.spill) + p.backdrop[0] * p.spill, 150 * (1 - p.spill) + p.backdrop[1] * p.spill,
                        120 * (1 - p.spill) + p.backdrop[2] * p.spill),
              ring);
    mask.setTo(255, ring);
    part({body.x + S(52), body.y - S(10)}, {S(14), S(70)}, -20, {180, 40, 40}, p.spill);  // right arm
  }
  // Lighting gain applies to everything, then sensor noise, then 8-bit quantisation.
  cv::Mat noise(h, w, CV_32FC3);
  cv::RNG rng(p.seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, p.noise_sigma);
  for (int y = 0; y < h; ++y) {
    auto* row = img.ptr<cv::Vec3f>(y);
    const auto* nrow = noise.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) row[x][c] = static_cast<float>(row[x][c] * p.light[c]) + nrow[x][c];
  }
  img.convertTo(*rgb, CV_8UC3);
  *truth = mask;
}

inline double IoU(const cv::Mat& a, const cv::Mat& b) {
  const int inter = cv::countNonZero(a & b);
  const int uni = cv::countNonZero(a | b);
  return uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
}

inline double F1(const cv::Mat& pred, const cv::Mat& truth) {
  const double tp = cv::countNonZero(pred & truth);
  const double fp = cv::countNonZero(pred & ~truth);
  const double fn = cv::countNonZero(~pred & truth);
  return tp == 0 ? 0.0 : 2 * tp / (2 * tp + fp + fn);
}

}  // namespace hullcast::capture::testing
