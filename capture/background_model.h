// Per-pixel background model of one camera and the foreground/background
// classification of each frame (thesis §1.2.1: the background of the empty room is
// captured, stored, and eliminated from every image; §1.2.3: shadows are the main
// source of silhouette errors).
//
// Statistical mode (Horprasert, Harwood & Davis, "A statistical approach for
// real-time robust background subtraction and shadow detection", ICCV Frame-Rate
// Workshop 1999): a pixel I is compared with its background colour E by
//   brightness distortion  α  = I·E / |E|²     (the scale of E closest to I)
//   chromaticity distortion CD = |I − αE|       (the distance from the line through E)
// each normalised by the pixel's own spread learnt from the empty-stage frames:
// a = RMS(α − 1), b = RMS(CD). Then
//   foreground   CD/b > chroma_threshold, or α < min_brightness (too dark for a
//                shadow: hair, dark clothing), or α > max_brightness
//   background   |α − 1|/a ≤ brightness_threshold
//   shadow       darker than that with the same chroma  → counted as background
//   highlight    brighter than that with the same chroma → counted as background
// Horprasert weights each channel by its own σ; this model treats the noise of a
// pixel as isotropic in RGB (after demosaicing the channels' noise is alike) and
// leaves the per-pixel variation to a and b. That keeps the per-pixel constants of
// the hot loop at 3 bytes of mean colour and one float, which matters because at
// 1920×1080 the subtraction is bound by memory traffic (issue 5: ≤ 3 ms a frame).
//
// Chroma-key mode (green screens, §1.2.1): a pixel is background when its chroma
// (the component of the colour orthogonal to grey) points at the key colour's
// chroma within an angle and is at least a fraction of the key's saturation
// relative to its brightness. Both tests are ratios, so a shadow on the backdrop
// (the same chroma, darker) stays background. Green spill on the actor (a weak
// tint of the key hue) fails the saturation test and stays foreground; Despill()
// removes the tint from the colour image used for texturing.
//
// Mono8 models always use the brightness-only test (mono_threshold, mono_shadows),
// whatever the mode.
//
// Combined mode: a pixel is foreground only when both tests say so (the key covers
// the backdrop, the statistics the parts of the room that are not green).
//
// Adaptation: outside the silhouette the model follows slow lighting drift with a
// running average (rate per update), a band of rows per call so the cost is spread
// over frames.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/bitmask.h"
#include "core/image.h"
#include "core/status.h"

namespace hullcast::capture {

enum class BackgroundMode { kStatistical, kChromaKey, kCombined };
const char* BackgroundModeName(BackgroundMode mode);

struct BackgroundOptions {
  BackgroundMode mode = BackgroundMode::kStatistical;

  // --- statistical mode (Horprasert 1999) ---
  // Chromaticity distortion above this many times the pixel's RMS chroma spread b
  // is foreground. For Gaussian noise CD²/b² is χ²(2)/2, so the false-positive rate
  // of one pixel is exp(−t²): 3.5 → 5e-6 (a few pixels a 1080p frame, removed by cleanup).
  double chroma_threshold = 3.5;
  // Brightness bounds (α = 1 is the background's brightness): darker than
  // min_brightness is a dark object, not a shadow (a cast shadow blocks the key light,
  // the fill and bounce light remain); brighter than max_brightness is foreground too.
  double min_brightness = 0.35;
  double max_brightness = 1.6;
  // Only for the 4-class Classify(): |α − 1| up to this many times a is background,
  // beyond it shadow (darker) or highlight (brighter).
  double brightness_threshold = 4.0;
  // Floors of the learnt spreads: a camera that compresses or a simulator without
  // noise would otherwise give zero spread and flag every quantisation step.
  double min_chroma_spread = 1.5;      // grey levels
  double min_brightness_spread = 0.01; // fraction of the background brightness
  // Mono8 cameras have no chroma: foreground when |I − E| exceeds this many times
  // the pixel's RMS spread, except (mono_shadows) darker values with α ≥ min_brightness.
  double mono_threshold = 4.0;
  bool mono_shadows = true;

  // --- chroma-key mode ---
  // Key colour in RGB; {0,0,0} = learn it as the median colour of the learning frames.
  std::array<uint8_t, 3> key_rgb = {0, 0, 0};
  // Largest angle between the pixel's chroma and the key's chroma.
  double key_max_angle_deg = 25.0;
  // The pixel's saturation (chroma length / brightness) must be at least this
  // fraction of the key's: spill and pale greens on the actor stay foreground.
  double key_min_saturation_ratio = 0.45;
  // Chroma length (grey levels) below which a pixel is too dark or grey to be key.
  double key_min_chroma = 6.0;

  // --- adaptation ---
  // Running-average rate of one Adapt() call on the rows it updates (0 = frozen).
  double adaptation_rate = 0.05;
  // Rows updated per Adapt() call, cycling through the image (0 = all rows).
  int adaptation_rows = 0;
  // Pixels within this distance of the foreground are not adapted (edges and
  // motion blur would leak the actor into the model).
  int adaptation_guard_px = 3;

  Status Validate() const;
};

// Per-pixel class of Classify().
enum class PixelClass : uint8_t { kBackground = 0, kShadow = 1, kHighlight = 2, kForeground = 3 };

struct BackgroundSummary {
  int frames_learnt = 0;
  int64_t updates = 0;   // Adapt() calls
  int64_t learnt_wall_ns = 0;  // WallNanos() when learnt (kept by Save/Load): the model's age
  double learn_ms = 0;
};

class BackgroundModel {
 public:
  BackgroundModel() = default;

  // Learns from frames of the empty stage (all the same size and channel count, RGB8
  // or Mono8). At least 2 frames for the statistics.
  static Result<BackgroundModel> Learn(const std::vector<ImageView>& frames, const BackgroundOptions& options);
  // Same, but pixels where exclude[i] is nonzero (CV_8UC1, one mask per frame) are
  // not learnt from frame i: learning while someone is on the stage, or from
  // simulated frames with known masks. A pixel excluded in all but one frame is
  // learnt from all frames.
  static Result<BackgroundModel> Learn(const std::vector<ImageView>& frames, const std::vector<cv::Mat>& exclude,
                                       const BackgroundOptions& options);

  bool empty() const { return width_ == 0; }
  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  const BackgroundOptions& options() const { return options_; }
  const BackgroundSummary& summary() const { return summary_; }
  // Changes the thresholds/mode (the learnt statistics stay).
  Status SetOptions(const BackgroundOptions& options);

  // Foreground bits of one frame: the fast path (AVX2 when the CPU has it).
  Status Subtract(const ImageView& image, BitMask* foreground) const;
  // Same, as a CV_8UC1 0/255 mask.
  Status Subtract(const ImageView& image, cv::Mat* mask) const;
  // 4-class labels (PixelClass values, CV_8UC1), for diagnostics and tests; scalar.
  Status Classify(const ImageView& image, cv::Mat* labels) const;

  // Running update of the rows of the next band with the pixels of `image` that are
  // farther than adaptation_guard_px from foreground (nonzero) pixels of `mask`.
  Status Adapt(const ImageView& image, const cv::Mat& mask);

  // The key colour in use (chroma-key and combined modes).
  std::array<uint8_t, 3> key_rgb() const { return key_rgb_; }
  // Mean background colour (CV_32FC3 or CV_32FC1) for inspection.
  cv::Mat MeanImage() const;

  // Binary file: header (magic, version, size, channels, key) then the statistics,
  // then a checksum. Load errors name the file and what is wrong with it.
  Status Save(const std::string& path) const;
  static Result<BackgroundModel> Load(const std::string& path);

  // Which kernel Subtract() runs ("avx2" or "scalar"); tests compare them.
  static const char* KernelName();
  // Forces the scalar kernel (tests, and comparing kernels in the benchmark).
  static void ForceScalarKernel(bool force);

 private:
  Status CheckImage(const ImageView& image) const;
  void CompileRows(int y0, int y1);  // statistics → the hot loop's constants
  void CompileKey();

  int width_ = 0, height_ = 0, channels_ = 0;
  BackgroundOptions options_;
  BackgroundSummary summary_;
  // Learnt statistics (planar, float): mean per channel, variance of α − 1, of CD.
  std::vector<float> mean_;      // channels_ planes of width_*height_
  std::vector<float> var_alpha_; // a²
  std::vector<float> var_cd_;    // b² (grey levels²); for Mono8 the variance of I
  std::array<uint8_t, 3> key_rgb_ = {0, 0, 0};
  int next_adapt_row_ = 0;

  // Compiled constants: mean rounded to 8 bits (planar rows), and the per-pixel
  // chroma threshold (chroma_threshold·b)² — or for Mono8 (mono_threshold·b)².
  std::vector<uint8_t> mean8_;   // channels_ planes
  std::vector<float> threshold_;
  // Chroma key constants: unit chroma axis of the key, its perpendicular, the
  // brightness axis, and the thresholds derived from the options.
  std::array<float, 3> key_axis_{}, key_perp_{}, grey_axis_{};
  float key_tan_ = 0, key_sat_ = 0, key_min_chroma_ = 0;
};

// Removes the key hue from pixels of the colour image (RGB8) where `mask` is
// nonzero: the part of each pixel's chroma along the key's chroma axis is taken
// out (never added), so green spill on skin and clothes turns neutral.
Status Despill(const ImageView& rgb, const cv::Mat& mask, std::array<uint8_t, 3> key_rgb, cv::Mat* out);

}  // namespace hullcast::capture
