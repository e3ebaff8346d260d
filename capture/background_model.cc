#include "capture/background_model.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "capture/background_kernels.h"
#include "core/clock.h"

namespace hullcast::capture {

namespace {

std::atomic<bool> g_force_scalar{false};

bool UseAvx2() {
#if defined(__x86_64__)
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has && !g_force_scalar.load(std::memory_order_relaxed);
#else
  return false;
#endif
}

std::string SizeString(int w, int h, int c) {
  std::ostringstream s;
  s << w << "x" << h << "x" << c;
  return s.str();
}

}  // namespace

const char* BackgroundModeName(BackgroundMode mode) {
  switch (mode) {
    case BackgroundMode::kStatistical: return "statistical";
    case BackgroundMode::kChromaKey: return "chroma_key";
    case BackgroundMode::kCombined: return "combined";
  }
  return "unknown";
}

Status BackgroundOptions::Validate() const {
  auto bad = [](const std::string& m) { return InvalidArgumentError("background options: " + m); };
  if (!(chroma_threshold > 0)) return bad("chroma_threshold must be > 0");
  if (!(min_brightness >= 0 && min_brightness < 1)) return bad("min_brightness must be in [0, 1)");
  if (!(max_brightness > 1)) return bad("max_brightness must be > 1");
  if (!(brightness_threshold > 0)) return bad("brightness_threshold must be > 0");
  if (!(min_chroma_spread > 0)) return bad("min_chroma_spread must be > 0");
  if (!(min_brightness_spread > 0)) return bad("min_brightness_spread must be > 0");
  if (!(mono_threshold > 0)) return bad("mono_threshold must be > 0");
  if (!(key_max_angle_deg > 0 && key_max_angle_deg < 90)) return bad("key_max_angle_deg must be in (0, 90)");
  if (!(key_min_saturation_ratio >= 0 && key_min_saturation_ratio <= 1))
    return bad("key_min_saturation_ratio must be in [0, 1]");
  if (!(key_min_chroma >= 0)) return bad("key_min_chroma must be >= 0");
  if (!(adaptation_rate >= 0 && adaptation_rate <= 1)) return bad("adaptation_rate must be in [0, 1]");
  if (adaptation_rows < 0) return bad("adaptation_rows must be >= 0");
  if (adaptation_guard_px < 0 || adaptation_guard_px > 64) return bad("adaptation_guard_px must be in [0, 64]");
  return Status::Ok();
}

// ---------------------------------------------------------------------------
// Learning.

Result<BackgroundModel> BackgroundModel::Learn(const std::vector<ImageView>& frames,
                                               const BackgroundOptions& options) {
  return Learn(frames, {}, options);
}

Result<BackgroundModel> BackgroundModel::Learn(const std::vector<ImageView>& frames, const std::vector<cv::Mat>& exclude,
                                               const BackgroundOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (frames.size() < 2) return InvalidArgumentError("background learning needs at least 2 frames, got " +
                                                     std::to_string(frames.size()));
  // uint32 sums of 8-bit products are exact up to 66 000 frames.
  if (frames.size() > 60000) return InvalidArgumentError("background learning: too many frames (max 60000)");
  const ImageView& f0 = frames[0];
  if (f0.empty()) return InvalidArgumentError("background learning: frame 0 is empty");
  if (f0.channels != 1 && f0.channels != 3)
    return InvalidArgumentError("background learning: " + std::to_string(f0.channels) +
                                " channels (RGB8 or Mono8 expected)");
  for (size_t i = 0; i < frames.size(); ++i) {
    const ImageView& f = frames[i];
    if (f.empty() || f.width != f0.width || f.height != f0.height || f.channels != f0.channels)
      return InvalidArgumentError("background learning: frame " + std::to_string(i) + " is " +
                                  SizeString(f.width, f.height, f.channels) + ", frame 0 is " +
                                  SizeString(f0.width, f0.height, f0.channels));
    if (f.stride < static_cast<size_t>(f.width) * f.channels)
      return InvalidArgumentError("background learning: frame " + std::to_string(i) + " has a stride below its row size");
  }
  if (!exclude.empty()) {
    if (exclude.size() != frames.size())
      return InvalidArgumentError("background learning: " + std::to_string(exclude.size()) + " exclusion masks for " +
                                  std::to_string(frames.size()) + " frames");
    for (size_t i = 0; i < exclude.size(); ++i)
      if (exclude[i].type() != CV_8UC1 || exclude[i].cols != f0.width || exclude[i].rows != f0.height)
        return InvalidArgumentError("background learning: exclusion mask " + std::to_string(i) +
                                    " is not CV_8UC1 of the frames' size");
  }
  Stopwatch watch;
  const int w = f0.width, h = f0.height, c = f0.channels;
  const size_t n = static_cast<size_t>(w) * h;

  BackgroundModel m;
  m.width_ = w;
  m.height_ = h;
  m.channels_ = c;
  m.options_ = options;
  m.mean_.resize(n * c);
  m.var_alpha_.resize(n);
  m.var_cd_.resize(n);

  // Per pixel: sums of the channels and of their products (exact, integer); the
  // mean and covariance then give the spreads of α and CD in closed form, since
  // both are (to first order) linear in I − E:
  //   var(α) = Eᵀ Σ E / |E|⁴,   E[CD²] = tr Σ − Eᵀ Σ E / |E|².
  const int np = c == 3 ? 9 : 2;
  std::vector<uint32_t> acc(n * np, 0);
  std::vector<uint32_t> count(n, static_cast<uint32_t>(frames.size()));
  auto accumulate = [&](const ImageView& f, int y, int x) {
    const uint8_t* src = f.row(y) + static_cast<size_t>(x) * c;
    uint32_t* a = acc.data() + (static_cast<size_t>(y) * w + x) * np;
    if (c == 3) {
      const uint32_t r = src[0], g = src[1], b = src[2];
      a[0] += r; a[1] += g; a[2] += b;
      a[3] += r * r; a[4] += g * g; a[5] += b * b;
      a[6] += r * g; a[7] += r * b; a[8] += g * b;
    } else {
      const uint32_t v = src[0];
      a[0] += v; a[1] += v * v;
    }
  };
  if (exclude.empty()) {
    for (const ImageView& f : frames)
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) accumulate(f, y, x);
  } else {
    std::fill(count.begin(), count.end(), 0);
    for (size_t i = 0; i < frames.size(); ++i)
      for (int y = 0; y < h; ++y) {
        const uint8_t* ex = exclude[i].ptr<uint8_t>(y);
        for (int x = 0; x < w; ++x) {
          if (ex[x]) continue;
          accumulate(frames[i], y, x);
          ++count[static_cast<size_t>(y) * w + x];
        }
      }
    // Pixels (almost) never free: learn them from every frame rather than not at all.
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        if (count[i] >= 2) continue;
        std::fill(acc.begin() + i * np, acc.begin() + (i + 1) * np, 0);
        for (const ImageView& f : frames) accumulate(f, y, x);
        count[i] = static_cast<uint32_t>(frames.size());
      }
  }
  for (size_t i = 0; i < n; ++i) {
    const uint32_t* a = acc.data() + i * np;
    const double k = static_cast<double>(count[i]);
    if (c == 3) {
      const double e[3] = {a[0] / k, a[1] / k, a[2] / k};
      double s[3][3];
      s[0][0] = a[3] / k - e[0] * e[0];
      s[1][1] = a[4] / k - e[1] * e[1];
      s[2][2] = a[5] / k - e[2] * e[2];
      s[0][1] = s[1][0] = a[6] / k - e[0] * e[1];
      s[0][2] = s[2][0] = a[7] / k - e[0] * e[2];
      s[1][2] = s[2][1] = a[8] / k - e[1] * e[2];
      double ese = 0;
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) ese += e[p] * s[p][q] * e[q];
      const double ee = std::max(e[0] * e[0] + e[1] * e[1] + e[2] * e[2], 1.0);
      const double tr = s[0][0] + s[1][1] + s[2][2];
      for (int ch = 0; ch < 3; ++ch) m.mean_[ch * n + i] = static_cast<float>(e[ch]);
      m.var_alpha_[i] = static_cast<float>(std::max(ese / (ee * ee), 0.0));
      m.var_cd_[i] = static_cast<float>(std::max(tr - ese / ee, 0.0));
    } else {
      const double e = a[0] / k;
      const double var = std::max(a[1] / k - e * e, 0.0);
      m.mean_[i] = static_cast<float>(e);
      m.var_alpha_[i] = static_cast<float>(var / std::max(e * e, 1.0));
      m.var_cd_[i] = static_cast<float>(var);
    }
  }
  if (c == 3 && options.key_rgb == std::array<uint8_t, 3>{0, 0, 0}) {
    // The key is the median background colour: robust to rigging and floor marks.
    std::array<uint8_t, 3> key{};
    const size_t step = std::max<size_t>(1, n / 20000);
    std::vector<float> v;
    for (int ch = 0; ch < 3; ++ch) {
      v.clear();
      for (size_t i = 0; i < n; i += step) v.push_back(m.mean_[ch * n + i]);
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      key[ch] = static_cast<uint8_t>(std::clamp(std::lround(v[v.size() / 2]), 0L, 255L));
    }
    m.key_rgb_ = key;
  } else {
    m.key_rgb_ = options.key_rgb;
  }
  m.mean8_.resize(n * c);
  m.threshold_.resize(n);
  m.CompileRows(0, h);
  m.CompileKey();
  m.summary_.frames_learnt = static_cast<int>(frames.size());
  m.summary_.learnt_wall_ns = WallNanos();
  m.summary_.learn_ms = watch.ElapsedMs();
  return m;
}

Status BackgroundModel::SetOptions(const BackgroundOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  options_ = options;
  if (options.key_rgb != std::array<uint8_t, 3>{0, 0, 0}) key_rgb_ = options.key_rgb;
  if (!empty()) {
    CompileRows(0, height_);
    CompileKey();
  }
  return Status::Ok();
}

void BackgroundModel::CompileRows(int y0, int y1) {
  const size_t n = static_cast<size_t>(width_) * height_;
  const double b_floor2 = options_.min_chroma_spread * options_.min_chroma_spread;
  const double t2 = (channels_ == 3 ? options_.chroma_threshold * options_.chroma_threshold
                                    : options_.mono_threshold * options_.mono_threshold);
  // Rows [y0, y1) are contiguous in every plane: plain loops over one plane at a
  // time, which the compiler vectorises (Adapt compiles the whole image every
  // frame by default, 200 views/s in the room; a libm lround per pixel and
  // channel was most of that).
  const size_t i0 = static_cast<size_t>(y0) * width_, i1 = static_cast<size_t>(y1) * width_;
  for (int ch = 0; ch < channels_; ++ch) {
    const float* mean = mean_.data() + ch * n;
    uint8_t* mean8 = mean8_.data() + ch * n;
    for (size_t i = i0; i < i1; ++i) {
      // clamp(lround(m), 1, 255), ≥ 1 so |E|² > 0: a black background pixel
      // still detects what is brighter. Exactly: m below 0 (or NaN) gives 1 like
      // lround's ≤ 0; for 0 ≤ m ≤ 256, m - trunc(m) is exact in float, and
      // rounding half away from zero adds one at a fraction of 0.5 or more.
      float m = mean[i];
      m = m > 0.0f ? m : 0.0f;
      m = m < 256.0f ? m : 256.0f;
      int r = static_cast<int>(m);
      r += (m - static_cast<float>(r)) >= 0.5f ? 1 : 0;
      r = r < 1 ? 1 : (r > 255 ? 255 : r);
      mean8[i] = static_cast<uint8_t>(r);
    }
  }
  for (size_t i = i0; i < i1; ++i) threshold_[i] = static_cast<float>(t2 * std::max<double>(var_cd_[i], b_floor2));
}

void BackgroundModel::CompileKey() {
  // Chroma plane: orthogonal to grey g = (1,1,1)/√3. The key's chroma axis u is the
  // key colour minus its grey part, normalised; v = g × u completes the frame.
  const double inv3 = 1.0 / std::sqrt(3.0);
  const double g[3] = {inv3, inv3, inv3};
  double k[3] = {double(key_rgb_[0]), double(key_rgb_[1]), double(key_rgb_[2])};
  const double kg = k[0] * g[0] + k[1] * g[1] + k[2] * g[2];
  double u[3] = {k[0] - kg * g[0], k[1] - kg * g[1], k[2] - kg * g[2]};
  double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  if (ul < 1e-6) {
    // A grey key has no hue; fall back to green so the constants stay finite
    // (chroma-key mode is meaningless for it and Validate of the caller should warn).
    u[0] = -1; u[1] = 2; u[2] = -1;
    ul = std::sqrt(6.0);
  }
  for (double& e : u) e /= ul;
  const double v[3] = {g[1] * u[2] - g[2] * u[1], g[2] * u[0] - g[0] * u[2], g[0] * u[1] - g[1] * u[0]};
  for (int i = 0; i < 3; ++i) {
    key_axis_[i] = static_cast<float>(u[i]);
    key_perp_[i] = static_cast<float>(v[i]);
    grey_axis_[i] = static_cast<float>(g[i]);
  }
  const double key_sat = ul / std::max(kg, 1.0);
  key_tan_ = static_cast<float>(std::tan(options_.key_max_angle_deg * M_PI / 180.0));
  key_sat_ = static_cast<float>(options_.key_min_saturation_ratio * key_sat);
  key_min_chroma_ = static_cast<float>(options_.key_min_chroma);
}

// ---------------------------------------------------------------------------
// Classification.

Status BackgroundModel::CheckImage(const ImageView& image) const {
  if (empty()) return FailedPreconditionError("background model is empty (not learnt or loaded)");
  if (image.empty()) return InvalidArgumentError("background subtraction: empty image");
  if (image.channels != channels_)
    return InvalidArgumentError("background subtraction: image has " + std::to_string(image.channels) +
                                " channels, the model " + std::to_string(channels_));
  if (image.width != width_ || image.height != height_)
    return InvalidArgumentError("background subtraction: image is " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + ", the model " + std::to_string(width_) + "x" +
                                std::to_string(height_));
  if (image.stride < static_cast<size_t>(image.width) * image.channels)
    return InvalidArgumentError("background subtraction: stride below the row size");
  return Status::Ok();
}

Status BackgroundModel::Subtract(const ImageView& image, BitMask* fg) const {
  HC_RETURN_IF_ERROR(CheckImage(image));
  fg->Reset(width_, height_);
  const size_t n = static_cast<size_t>(width_) * height_;
  const bool avx2 = UseAvx2();
  if (channels_ == 1) {
    const float amin = static_cast<float>(options_.min_brightness);
    const bool shadows = options_.mono_shadows;
    for (int y = 0; y < height_; ++y) {
      const uint8_t* src = image.row(y);
      const uint8_t* e = mean8_.data() + static_cast<size_t>(y) * width_;
      const float* thr = threshold_.data() + static_cast<size_t>(y) * width_;
      uint64_t* bits = fg->row(y);
      for (int x = 0; x < width_; ++x) {
        const float d = static_cast<float>(src[x]) - static_cast<float>(e[x]);
        bool f = d * d > thr[x];
        if (shadows && d < 0 && src[x] >= amin * e[x]) f = false;
        bits[x >> 6] |= static_cast<uint64_t>(f) << (x & 63);
      }
    }
    return Status::Ok();
  }
  const bool stat = options_.mode != BackgroundMode::kChromaKey;
  const bool key = options_.mode != BackgroundMode::kStatistical;
  std::vector<uint64_t> key_bits;
  if (stat && key) key_bits.resize(fg->words_per_row);
  for (int y = 0; y < height_; ++y) {
    const size_t off = static_cast<size_t>(y) * width_;
    if (stat) {
      internal::StatRow r{image.row(y), mean8_.data() + off, mean8_.data() + n + off, mean8_.data() + 2 * n + off,
                          threshold_.data() + off, width_, static_cast<float>(options_.min_brightness),
                          static_cast<float>(options_.max_brightness), fg->row(y)};
#if defined(__x86_64__)
      if (avx2) internal::StatRowAvx2(r); else internal::StatRowScalar(r);
#else
      internal::StatRowScalar(r);
#endif
    }
    if (key) {
      internal::KeyRow k{};
      k.rgb = image.row(y);
      k.width = width_;
      for (int i = 0; i < 3; ++i) {
        k.axis[i] = key_axis_[i];
        k.perp[i] = key_perp_[i];
        k.grey[i] = grey_axis_[i];
      }
      k.tan = key_tan_;
      k.sat = key_sat_;
      k.min_chroma = key_min_chroma_;
      k.bits = stat ? key_bits.data() : fg->row(y);
      if (stat) std::fill(key_bits.begin(), key_bits.end(), 0);
#if defined(__x86_64__)
      if (avx2) internal::KeyRowAvx2(k); else internal::KeyRowScalar(k);
#else
      internal::KeyRowScalar(k);
#endif
      if (stat) {
        uint64_t* row = fg->row(y);
        for (int w = 0; w < fg->words_per_row; ++w) row[w] &= key_bits[w];
      }
    }
  }
  return Status::Ok();
}

Status BackgroundModel::Subtract(const ImageView& image, cv::Mat* mask) const {
  BitMask bits;
  HC_RETURN_IF_ERROR(Subtract(image, &bits));
  mask->create(height_, width_, CV_8UC1);
  for (int y = 0; y < height_; ++y) {
    uint8_t* dst = mask->ptr<uint8_t>(y);
    const uint64_t* row = bits.row(y);
    for (int x = 0; x < width_; ++x) dst[x] = ((row[x >> 6] >> (x & 63)) & 1) ? 255 : 0;
  }
  return Status::Ok();
}

Status BackgroundModel::Classify(const ImageView& image, cv::Mat* labels) const {
  HC_RETURN_IF_ERROR(CheckImage(image));
  labels->create(height_, width_, CV_8UC1);
  const size_t n = static_cast<size_t>(width_) * height_;
  const double a_floor = options_.min_brightness_spread;
  const double b_floor = options_.min_chroma_spread;
  for (int y = 0; y < height_; ++y) {
    const uint8_t* src = image.row(y);
    uint8_t* dst = labels->ptr<uint8_t>(y);
    for (int x = 0; x < width_; ++x) {
      const size_t i = static_cast<size_t>(y) * width_ + x;
      const double a = std::max<double>(std::sqrt(var_alpha_[i]), a_floor);
      const double b = std::max<double>(std::sqrt(var_cd_[i]), b_floor);
      double alpha, cd;
      if (channels_ == 3) {
        double e[3], v[3], ee = 0, ie = 0;
        for (int ch = 0; ch < 3; ++ch) {
          e[ch] = std::max<double>(mean_[ch * n + i], 0.5);
          v[ch] = src[3 * x + ch];
          ee += e[ch] * e[ch];
          ie += v[ch] * e[ch];
        }
        alpha = ie / ee;
        double c2 = 0;
        for (int ch = 0; ch < 3; ++ch) c2 += (v[ch] - alpha * e[ch]) * (v[ch] - alpha * e[ch]);
        cd = std::sqrt(c2) / b;
      } else {
        const double e = std::max<double>(mean_[i], 0.5);
        alpha = src[x] / e;
        cd = 0;  // no chroma in Mono8
      }
      PixelClass cls;
      if (cd > options_.chroma_threshold || alpha < options_.min_brightness || alpha > options_.max_brightness) {
        cls = PixelClass::kForeground;
      } else if (std::abs(alpha - 1.0) <= options_.brightness_threshold * a) {
        cls = PixelClass::kBackground;
      } else {
        cls = alpha < 1 ? PixelClass::kShadow : PixelClass::kHighlight;
      }
      if (channels_ == 3 && options_.mode != BackgroundMode::kStatistical) {
        internal::KeyRow k{};
        for (int c = 0; c < 3; ++c) {
          k.axis[c] = key_axis_[c];
          k.perp[c] = key_perp_[c];
          k.grey[c] = grey_axis_[c];
        }
        k.tan = key_tan_;
        k.sat = key_sat_;
        k.min_chroma = key_min_chroma_;
        const bool is_key = internal::KeyBackground(src[3 * x], src[3 * x + 1], src[3 * x + 2], k);
        if (options_.mode == BackgroundMode::kChromaKey) {
          cls = is_key ? (alpha < 1 - options_.brightness_threshold * a ? PixelClass::kShadow : PixelClass::kBackground)
                       : PixelClass::kForeground;
        } else if (is_key && cls == PixelClass::kForeground) {
          cls = PixelClass::kBackground;
        }
      }
      dst[x] = static_cast<uint8_t>(cls);
    }
  }
  return Status::Ok();
}

// ---------------------------------------------------------------------------
// Adaptation.

Status BackgroundModel::Adapt(const ImageView& image, const cv::Mat& mask) {
  HC_RETURN_IF_ERROR(CheckImage(image));
  if (mask.rows != height_ || mask.cols != width_ || mask.type() != CV_8UC1)
    return InvalidArgumentError("background adaptation: mask must be CV_8UC1 of the model's size " +
                                std::to_string(width_) + "x" + std::to_string(height_));
  const double rate = options_.adaptation_rate;
  const int band = options_.adaptation_rows == 0 ? height_ : std::min(options_.adaptation_rows, height_);
  const int y0 = next_adapt_row_ % height_;
  const int y1 = std::min(y0 + band, height_);
  next_adapt_row_ = y1 >= height_ ? 0 : y1;
  ++summary_.updates;
  if (rate <= 0) return Status::Ok();

  // Foreground grown by the guard distance, on the band (with the guard rows around it).
  const int g = options_.adaptation_guard_px;
  const int r0 = std::max(0, y0 - g), r1 = std::min(height_, y1 + g);
  cv::Mat grown;
  if (g > 0) {
    cv::dilate(mask.rowRange(r0, r1), grown, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * g + 1, 2 * g + 1)));
  } else {
    grown = mask.rowRange(r0, r1);
  }
  const size_t n = static_cast<size_t>(width_) * height_;
  const float fr = static_cast<float>(rate);
  // Background pixels follow their own running average. Pixels under (or next to)
  // the actor cannot be observed, but lighting drift is smooth in space: they take
  // the band's mean relative change of the background, so the rim of the silhouette
  // does not drift out of the model and creep outwards frame after frame.
  double sum_obs[3] = {0, 0, 0}, sum_model[3] = {0, 0, 0};
  int64_t guarded = 0;
  for (int y = y0; y < y1; ++y) {
    const uint8_t* src = image.row(y);
    const uint8_t* gm = grown.ptr<uint8_t>(y - r0);
    for (int x = 0; x < width_; ++x) {
      if (gm[x]) {
        ++guarded;
        continue;
      }
      const size_t i = static_cast<size_t>(y) * width_ + x;
      if (channels_ == 3) {
        float e[3], v[3], ee = 0, ie = 0;
        for (int ch = 0; ch < 3; ++ch) {
          e[ch] = mean_[ch * n + i];
          v[ch] = src[3 * x + ch];
          ee += e[ch] * e[ch];
          ie += v[ch] * e[ch];
          sum_obs[ch] += v[ch];
          sum_model[ch] += e[ch];
        }
        ee = std::max(ee, 1.0f);
        const float alpha = ie / ee;
        float c2 = 0;
        for (int ch = 0; ch < 3; ++ch) c2 += (v[ch] - alpha * e[ch]) * (v[ch] - alpha * e[ch]);
        var_alpha_[i] += fr * ((alpha - 1) * (alpha - 1) - var_alpha_[i]);
        var_cd_[i] += fr * (c2 - var_cd_[i]);
        for (int ch = 0; ch < 3; ++ch) mean_[ch * n + i] += fr * (v[ch] - e[ch]);
      } else {
        const float e = mean_[i];
        const float d = src[x] - e;
        sum_obs[0] += src[x];
        sum_model[0] += e;
        var_cd_[i] += fr * (d * d - var_cd_[i]);
        var_alpha_[i] += fr * (d * d / std::max(e * e, 1.0f) - var_alpha_[i]);
        mean_[i] += fr * d;
      }
    }
  }
  if (guarded > 0 && sum_model[0] + sum_model[1] + sum_model[2] > 0) {
    float gain[3];
    for (int ch = 0; ch < channels_; ++ch) {
      const double g = sum_model[ch] > 0 ? sum_obs[ch] / sum_model[ch] : 1.0;
      gain[ch] = static_cast<float>(1.0 + rate * (std::clamp(g, 0.5, 2.0) - 1.0));
    }
    for (int y = y0; y < y1; ++y) {
      const uint8_t* gm = grown.ptr<uint8_t>(y - r0);
      for (int x = 0; x < width_; ++x) {
        if (!gm[x]) continue;
        const size_t i = static_cast<size_t>(y) * width_ + x;
        for (int ch = 0; ch < channels_; ++ch) mean_[ch * n + i] *= gain[ch];
      }
    }
  }
  CompileRows(y0, y1);
  return Status::Ok();
}

cv::Mat BackgroundModel::MeanImage() const {
  if (empty()) return {};
  const size_t n = static_cast<size_t>(width_) * height_;
  if (channels_ == 1) return cv::Mat(height_, width_, CV_32FC1, const_cast<float*>(mean_.data())).clone();
  std::vector<cv::Mat> planes;
  for (int ch = 0; ch < 3; ++ch)
    planes.emplace_back(height_, width_, CV_32FC1, const_cast<float*>(mean_.data() + ch * n));
  cv::Mat out;
  cv::merge(planes, out);
  return out;
}

// ---------------------------------------------------------------------------
// Save / load.

namespace {

constexpr char kMagic[8] = {'H', 'C', 'B', 'G', 'M', 'O', 'D', 'L'};
constexpr uint32_t kVersion = 1;

#pragma pack(push, 1)
struct FileHeader {
  char magic[8];
  uint32_t version;
  uint32_t width;
  uint32_t height;
  uint32_t channels;
  uint32_t frames_learnt;
  uint8_t key_rgb[3];
  uint8_t reserved;
  int64_t learnt_wall_ns;  // when the statistics were learnt (model age for health)
  uint64_t payload_bytes;  // floats: mean (channels planes), var_alpha, var_cd
};
#pragma pack(pop)
static_assert(sizeof(FileHeader) == 48);

uint64_t Fnv1a(const void* data, size_t size, uint64_t h = 1469598103934665603ull) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

Status BackgroundModel::Save(const std::string& path) const {
  if (empty()) return FailedPreconditionError(path + ": cannot save an empty background model");
  FileHeader hdr{};
  std::memcpy(hdr.magic, kMagic, 8);
  hdr.version = kVersion;
  hdr.width = width_;
  hdr.height = height_;
  hdr.channels = channels_;
  hdr.frames_learnt = summary_.frames_learnt;
  hdr.learnt_wall_ns = summary_.learnt_wall_ns;
  for (int i = 0; i < 3; ++i) hdr.key_rgb[i] = key_rgb_[i];
  hdr.payload_bytes = (mean_.size() + var_alpha_.size() + var_cd_.size()) * sizeof(float);
  uint64_t sum = Fnv1a(mean_.data(), mean_.size() * sizeof(float));
  sum = Fnv1a(var_alpha_.data(), var_alpha_.size() * sizeof(float), sum);
  sum = Fnv1a(var_cd_.data(), var_cd_.size() * sizeof(float), sum);
  // Write to a temporary and rename, so a crash never leaves a half-written model.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return IoError(path + ": cannot open for writing");
    out.write(reinterpret_cast<const char*>(&hdr), sizeof hdr);
    out.write(reinterpret_cast<const char*>(mean_.data()), mean_.size() * sizeof(float));
    out.write(reinterpret_cast<const char*>(var_alpha_.data()), var_alpha_.size() * sizeof(float));
    out.write(reinterpret_cast<const char*>(var_cd_.data()), var_cd_.size() * sizeof(float));
    out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    out.flush();
    if (!out) return IoError(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) return IoError(path + ": cannot rename " + tmp);
  return Status::Ok();
}

Result<BackgroundModel> BackgroundModel::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return NotFoundError(path + ": cannot open background model");
  const int64_t file_size = static_cast<int64_t>(in.tellg());
  in.seekg(0);
  FileHeader hdr{};
  if (file_size < static_cast<int64_t>(sizeof hdr))
    return DataLossError(path + ": truncated background model: " + std::to_string(file_size) +
                         " bytes, the header alone is " + std::to_string(sizeof hdr));
  in.read(reinterpret_cast<char*>(&hdr), sizeof hdr);
  if (std::memcmp(hdr.magic, kMagic, 8) != 0)
    return InvalidArgumentError(path + ": not a hullcast background model (wrong magic)");
  if (hdr.version != kVersion)
    return InvalidArgumentError(path + ": background model version " + std::to_string(hdr.version) +
                                " is not supported (expected " + std::to_string(kVersion) + ")");
  if (hdr.width == 0 || hdr.height == 0 || hdr.width > 65536 || hdr.height > 65536 ||
      (hdr.channels != 1 && hdr.channels != 3))
    return DataLossError(path + ": corrupt header: size " + SizeString(hdr.width, hdr.height, hdr.channels));
  const uint64_t n = static_cast<uint64_t>(hdr.width) * hdr.height;
  const uint64_t expect_payload = n * (hdr.channels + 2) * sizeof(float);
  if (hdr.payload_bytes != expect_payload)
    return DataLossError(path + ": wrong size: header says " + SizeString(hdr.width, hdr.height, hdr.channels) +
                         " (" + std::to_string(expect_payload) + " bytes of statistics) but " +
                         std::to_string(hdr.payload_bytes) + " bytes");
  const int64_t expect_file = static_cast<int64_t>(sizeof hdr + expect_payload + sizeof(uint64_t));
  if (file_size < expect_file)
    return DataLossError(path + ": truncated background model: " + std::to_string(file_size) + " bytes, expected " +
                         std::to_string(expect_file));
  if (file_size > expect_file)
    return DataLossError(path + ": wrong size: " + std::to_string(file_size) + " bytes, expected " +
                         std::to_string(expect_file) + " (trailing data)");
  BackgroundModel m;
  m.width_ = static_cast<int>(hdr.width);
  m.height_ = static_cast<int>(hdr.height);
  m.channels_ = static_cast<int>(hdr.channels);
  m.mean_.resize(n * hdr.channels);
  m.var_alpha_.resize(n);
  m.var_cd_.resize(n);
  uint64_t stored = 0;
  in.read(reinterpret_cast<char*>(m.mean_.data()), m.mean_.size() * sizeof(float));
  in.read(reinterpret_cast<char*>(m.var_alpha_.data()), n * sizeof(float));
  in.read(reinterpret_cast<char*>(m.var_cd_.data()), n * sizeof(float));
  in.read(reinterpret_cast<char*>(&stored), sizeof stored);
  if (!in) return IoError(path + ": read failed");
  uint64_t sum = Fnv1a(m.mean_.data(), m.mean_.size() * sizeof(float));
  sum = Fnv1a(m.var_alpha_.data(), n * sizeof(float), sum);
  sum = Fnv1a(m.var_cd_.data(), n * sizeof(float), sum);
  if (sum != stored) return DataLossError(path + ": corrupt background model (checksum mismatch)");
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(m.var_alpha_[i]) || !std::isfinite(m.var_cd_[i]) || m.var_alpha_[i] < 0 || m.var_cd_[i] < 0)
      return DataLossError(path + ": corrupt background model (invalid spread at pixel " + std::to_string(i) + ")");
  }
  m.key_rgb_ = {hdr.key_rgb[0], hdr.key_rgb[1], hdr.key_rgb[2]};
  m.options_.key_rgb = m.key_rgb_;
  m.summary_.frames_learnt = static_cast<int>(hdr.frames_learnt);
  m.summary_.learnt_wall_ns = hdr.learnt_wall_ns;
  m.mean8_.resize(n * hdr.channels);
  m.threshold_.resize(n);
  m.CompileRows(0, m.height_);
  m.CompileKey();
  return m;
}

const char* BackgroundModel::KernelName() { return UseAvx2() ? "avx2" : "scalar"; }
void BackgroundModel::ForceScalarKernel(bool force) { g_force_scalar.store(force); }

// ---------------------------------------------------------------------------

Status Despill(const ImageView& rgb, const cv::Mat& mask, std::array<uint8_t, 3> key_rgb, cv::Mat* out) {
  if (rgb.empty() || rgb.channels != 3) return InvalidArgumentError("despill: RGB8 image expected");
  if (mask.rows != rgb.height || mask.cols != rgb.width || mask.type() != CV_8UC1)
    return InvalidArgumentError("despill: mask must be CV_8UC1 of the image's size");
  const double inv3 = 1.0 / std::sqrt(3.0);
  double k[3] = {double(key_rgb[0]), double(key_rgb[1]), double(key_rgb[2])};
  const double kg = (k[0] + k[1] + k[2]) * inv3;
  double u[3] = {k[0] - kg * inv3, k[1] - kg * inv3, k[2] - kg * inv3};
  const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  if (ul < 1e-6) return InvalidArgumentError("despill: the key colour is grey (it has no hue to remove)");
  for (double& e : u) e /= ul;
  out->create(rgb.height, rgb.width, CV_8UC3);
  for (int y = 0; y < rgb.height; ++y) {
    const uint8_t* src = rgb.row(y);
    const uint8_t* m = mask.ptr<uint8_t>(y);
    uint8_t* dst = out->ptr<uint8_t>(y);
    for (int x = 0; x < rgb.width; ++x) {
      const uint8_t* p = src + 3 * x;
      uint8_t* q = dst + 3 * x;
      double beta = 0;
      if (m[x]) beta = p[0] * u[0] + p[1] * u[1] + p[2] * u[2];
      if (beta <= 0) {
        q[0] = p[0]; q[1] = p[1]; q[2] = p[2];
        continue;
      }
      // u is orthogonal to grey, so subtracting β·u keeps the brightness.
      for (int c = 0; c < 3; ++c) q[c] = static_cast<uint8_t>(std::clamp(std::lround(p[c] - beta * u[c]), 0L, 255L));
    }
  }
  return Status::Ok();
}

}  // namespace hullcast::capture
