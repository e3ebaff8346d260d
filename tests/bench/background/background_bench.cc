// Background subtraction benchmark (issue 5, acceptance 5): ours beside OpenCV's
// BackgroundSubtractorMOG2 (detectShadows = true, shadows counted as background)
// and BackgroundSubtractorKNN in the same process, single-threaded, on sequences
// with cast shadows, at 1920×1080 and 640×480.
//
// Sequences: the synthetic studio of tests/unit/capture/synthetic_scene.h (a lit
// "person" walking across a green backdrop with its cast shadow and sensor noise),
// and, with --sim, the simulator's rendered studio (simulator/studio.h; camera 0,
// walk motion, shadows on) where the background is learnt from frames with the
// actor's true mask (grown) excluded, because the simulator has no empty-stage mode.
//
// Figures: IoU and F1 against the true masks; ms per frame of ours (subtraction +
// cleanup + contours) and of MOG2/KNN apply() alone (their cleanup and contours
// not counted, which favours them), and the ratios.
//
//   build-*/tests/bench/background/background_bench [--frames N] [--learn K] [--sim] [--small-only]
#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include "capture/background_model.h"
#include "capture/silhouette.h"
#include "core/clock.h"
#include "simulator/studio.h"
#include "tests/unit/capture/synthetic_scene.h"

namespace {

using namespace hullcast;
using namespace hullcast::capture;

ImageView View(const cv::Mat& m) { return {m.data, m.cols, m.rows, m.channels(), m.step[0]}; }

// CPU time of this thread: on a shared machine wall time also counts the slices
// other processes get, so both are reported; ratios use CPU time.
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Sequence {
  std::string name;
  std::vector<cv::Mat> learn;          // RGB frames for learning
  std::vector<cv::Mat> learn_exclude;  // optional: masks of pixels not to learn (nonzero)
  std::vector<cv::Mat> frames;         // RGB test frames
  std::vector<cv::Mat> truth;          // CV_8UC1 0/255
};

struct Scores {
  std::vector<double> iou, f1, ms, cpu;
  void Add(const cv::Mat& pred, const cv::Mat& truth, double t, double c) {
    iou.push_back(testing::IoU(pred, truth));
    f1.push_back(testing::F1(pred, truth));
    ms.push_back(t);
    cpu.push_back(c);
  }
  static double Mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
  static double Median(std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  }
};

Sequence Synthetic(int w, int h, int learn, int frames) {
  Sequence s;
  s.name = "synthetic " + std::to_string(w) + "x" + std::to_string(h);
  testing::SceneParams p;
  p.width = w;
  p.height = h;
  p.person = false;
  for (int i = 0; i < learn; ++i) {
    p.seed = 10 + i;
    cv::Mat rgb, t;
    testing::RenderScene(p, &rgb, &t);
    s.learn.push_back(rgb);
  }
  p.person = true;
  for (int i = 0; i < frames; ++i) {
    p.seed = 1000 + i;
    p.position = 0.25 + 0.5 * i / std::max(1, frames - 1);  // walks across the stage
    cv::Mat rgb, t;
    testing::RenderScene(p, &rgb, &t);
    s.frames.push_back(rgb);
    s.truth.push_back(t);
  }
  return s;
}

Result<Sequence> Simulated(int w, int h, int learn, int frames) {
  sim::SimOptions o;
  o.width = w;
  o.height = h;
  o.motion = "walk";
  o.num_cameras = 1;
  HC_ASSIGN_OR_RETURN(auto studio, sim::Studio::Create(o));
  Sequence s;
  s.name = "simulator " + std::to_string(w) + "x" + std::to_string(h);
  // Learning frames spread over the motion, so every backdrop pixel is seen free.
  const cv::Mat grow = cv::getStructuringElement(cv::MORPH_ELLIPSE, {15, 15});
  for (int i = 0; i < learn; ++i) {
    sim::RenderedView v;
    HC_RETURN_IF_ERROR(studio->RenderView(500 + 37 * i, 0, &v));
    cv::Mat ex;
    cv::dilate(v.mask, ex, grow);
    s.learn.push_back(v.rgb);
    s.learn_exclude.push_back(ex);
  }
  for (int i = 0; i < frames; ++i) {
    sim::RenderedView v;
    HC_RETURN_IF_ERROR(studio->RenderView(i, 0, &v));
    s.frames.push_back(v.rgb);
    s.truth.push_back(v.mask);
  }
  return s;
}

std::string g_dump;  // --dump DIR: one test frame (--dump-frame K, default the middle), our masks, the truth
int g_dump_frame = -1;

void RunSequence(const Sequence& seq) {
  std::printf("\n== %s: %zu learning frames, %zu test frames ==\n", seq.name.c_str(), seq.learn.size(),
              seq.frames.size());
  // Ours.
  std::vector<ImageView> views;
  for (const auto& f : seq.learn) views.push_back(View(f));
  Result<BackgroundModel> model = seq.learn_exclude.empty()
                                      ? BackgroundModel::Learn(views, {})
                                      : BackgroundModel::Learn(views, seq.learn_exclude, {});
  if (!model.ok()) {
    std::printf("learn failed: %s\n", model.status().ToString().c_str());
    return;
  }
  SilhouetteExtractor ex;
  SilhouetteResult res;
  cv::Mat mask;
  Scores ours;
  double sub = 0, cln = 0, con = 0;
  int64_t verts = 0;
  // One warm-up frame so first-touch page faults of the buffers are not timed.
  (void)ex.Process(*model, View(seq.frames[0]), &mask, &res);
  for (size_t i = 0; i < seq.frames.size(); ++i) {
    Stopwatch w;
    const double c0 = ThreadCpuMs();
    const Status st = ex.Process(*model, View(seq.frames[i]), &mask, &res);
    const double cpu = ThreadCpuMs() - c0;
    const double ms = w.ElapsedMs();
    if (!st.ok()) {
      std::printf("process failed: %s\n", st.ToString().c_str());
      return;
    }
    ours.Add(mask, seq.truth[i], ms, cpu);
    if (!g_dump.empty()) std::printf("frame %zu IoU %.4f\n", i, ours.iou.back());
    if (!g_dump.empty() && static_cast<int>(i) == (g_dump_frame >= 0 ? g_dump_frame : static_cast<int>(seq.frames.size() / 2))) {
      std::string tag = g_dump + "/" + std::to_string(mask.cols) + (seq.learn_exclude.empty() ? "_syn" : "_sim");
      cv::Mat bgr, raw;
      cv::cvtColor(seq.frames[i], bgr, cv::COLOR_RGB2BGR);
      cv::imwrite(tag + "_rgb.png", bgr);
      cv::imwrite(tag + "_ours.png", mask);
      cv::imwrite(tag + "_truth.png", seq.truth[i]);
      (void)model->Subtract(View(seq.frames[i]), &raw);
      cv::imwrite(tag + "_raw.png", raw);
      std::printf("dumped %s_*.png: fp %d fn %d\n", tag.c_str(), cv::countNonZero(mask & ~seq.truth[i]),
                  cv::countNonZero(~mask & seq.truth[i]));
    }
    sub += res.summary.subtract_ms;
    cln += res.summary.cleanup_ms;
    con += res.summary.contour_ms;
    verts += res.summary.vertices;
  }
  const double n = static_cast<double>(seq.frames.size());
  // The subtraction kernel alone, AVX2 (when the CPU has it) and the baseline build.
  auto kernel_cpu = [&](bool scalar) {
    BackgroundModel::ForceScalarKernel(scalar);
    BitMask bits;
    std::vector<double> t;
    for (const auto& f : seq.frames) {
      const double c0 = ThreadCpuMs();
      (void)model->Subtract(View(f), &bits);
      t.push_back(ThreadCpuMs() - c0);
    }
    BackgroundModel::ForceScalarKernel(false);
    return Scores::Median(t);
  };
  const double k_fast = kernel_cpu(false), k_scalar = kernel_cpu(true);

  // OpenCV baselines: fed the learning frames first, then the test frames; their
  // masks (255 foreground, 127 shadow) thresholded so shadows count as background.
  // The IoU is also reported after our cleanup of their masks (their best case).
  auto baseline = [&](cv::Ptr<cv::BackgroundSubtractor> bs, Scores* raw, Scores* cleaned) {
    cv::Mat fg;
    for (const auto& f : seq.learn) bs->apply(f, fg);
    SilhouetteExtractor cleaner;
    SilhouetteResult r;
    cv::Mat clean;
    for (size_t i = 0; i < seq.frames.size(); ++i) {
      Stopwatch w;
      const double c0 = ThreadCpuMs();
      bs->apply(seq.frames[i], fg);
      const double cpu = ThreadCpuMs() - c0;
      const double ms = w.ElapsedMs();
      const cv::Mat m = fg == 255;
      raw->Add(m, seq.truth[i], ms, cpu);
      (void)cleaner.ProcessMask(m, &clean, &r);
      cleaned->Add(clean, seq.truth[i], ms, cpu);
    }
  };
  Scores mog_raw, mog_clean, knn_raw, knn_clean;
  // Their shadow threshold (darkest shadow, as a fraction of the background's
  // brightness; OpenCV's default 0.5) set to ours, min_brightness, so both accept
  // the same shadows.
  const double shadow_limit = BackgroundOptions{}.min_brightness;
  auto mog2 = cv::createBackgroundSubtractorMOG2(500, 16, true);
  mog2->setShadowThreshold(shadow_limit);
  auto knn = cv::createBackgroundSubtractorKNN(500, 400, true);
  knn->setShadowThreshold(shadow_limit);
  baseline(mog2, &mog_raw, &mog_clean);
  baseline(knn, &knn_raw, &knn_clean);

  std::printf("%-34s %8s %8s %12s %12s %12s\n", "method", "IoU", "F1", "wall ms mean", "wall median", "cpu ms median");
  auto row = [](const char* name, const Scores& s) {
    std::printf("%-34s %8.4f %8.4f %12.3f %12.3f %12.3f\n", name, Scores::Mean(s.iou), Scores::Mean(s.f1),
                Scores::Mean(s.ms), Scores::Median(s.ms), Scores::Median(s.cpu));
  };
  row("ours (subtract+cleanup+contours)", ours);
  row("MOG2 apply (raw mask)", mog_raw);
  row("MOG2 apply + our cleanup (IoU)", mog_clean);
  row("KNN apply (raw mask)", knn_raw);
  row("KNN apply + our cleanup (IoU)", knn_clean);
  std::printf("ours split: subtract %.3f ms, cleanup %.3f ms, contours %.3f ms, %.0f contour vertices/frame, kernel %s\n",
              sub / n, cln / n, con / n, verts / n, BackgroundModel::KernelName());
  const double ours_cpu = Scores::Median(ours.cpu);
  std::printf("subtraction kernel alone (cpu median): %s %.3f ms, scalar %.3f ms (%.1fx)\n",
              BackgroundModel::KernelName(), k_fast, k_scalar, k_scalar / k_fast);
  std::printf("speed-up vs MOG2 (cpu medians): %.1fx (wall medians %.1fx)   vs KNN: %.1fx\n",
              Scores::Median(mog_raw.cpu) / ours_cpu, Scores::Median(mog_raw.ms) / Scores::Median(ours.ms),
              Scores::Median(knn_raw.cpu) / ours_cpu);
  std::printf("IoU ours - MOG2: %+.4f (raw), %+.4f (MOG2 cleaned)\n", Scores::Mean(ours.iou) - Scores::Mean(mog_raw.iou),
              Scores::Mean(ours.iou) - Scores::Mean(mog_clean.iou));
  const bool is1080 = seq.frames[0].cols == 1920 && seq.frames[0].rows == 1080;
  if (is1080) {
    std::printf("target <= 3 ms per 1920x1080 frame on one core: %s (cpu median %.3f ms, wall median %.3f ms)\n",
                ours_cpu <= 3.0 ? "met" : "NOT met", ours_cpu, Scores::Median(ours.ms));
  }
  std::printf("target >= 5x MOG2: %s; target IoU >= MOG2's (raw / cleaned): %s / %s\n",
              Scores::Median(mog_raw.cpu) / ours_cpu >= 5 ? "met" : "NOT met",
              Scores::Mean(ours.iou) >= Scores::Mean(mog_raw.iou) ? "met" : "NOT met",
              Scores::Mean(ours.iou) >= Scores::Mean(mog_clean.iou) ? "met" : "NOT met");
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 30, learn = 20;
  bool with_sim = false, small_only = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--learn") && i + 1 < argc) learn = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--sim")) with_sim = true;
    else if (!std::strcmp(argv[i], "--small-only")) small_only = true;
    else if (!std::strcmp(argv[i], "--dump") && i + 1 < argc) g_dump = argv[++i];
    else if (!std::strcmp(argv[i], "--dump-frame") && i + 1 < argc) g_dump_frame = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--frames N] [--learn K] [--sim] [--small-only] [--dump DIR]\n", argv[0]);
      return 2;
    }
  }
  cv::setNumThreads(1);  // one core for everyone
  std::printf("background bench: single-threaded (cv::setNumThreads(1)), %d test frames, %d learning frames\n", frames,
              learn);
  std::vector<std::pair<int, int>> sizes = {{640, 480}};
  if (!small_only) sizes.push_back({1920, 1080});
  for (auto [w, h] : sizes) RunSequence(Synthetic(w, h, learn, frames));
  if (with_sim) {
    for (auto [w, h] : sizes) {
      auto seq = Simulated(w, h, learn, frames);
      if (!seq.ok()) {
        std::printf("simulator sequence %dx%d failed: %s\n", w, h, seq.status().ToString().c_str());
        continue;
      }
      RunSequence(*seq);
    }
  }
  return 0;
}
