// hullcast reconstruct: the offline exact visual hull (DESIGN.md §5, issue 4).
// Pairs the sorted --cameras files (3×4 projection text, OpenCV YAML or a
// studio calibration) with the sorted --masks images (foreground > 127),
// extracts contours, runs EPVH, optionally colours the vertices from
// --colour-images, writes the mesh (PLY/OFF/OBJ by extension) and --stats JSON.
#include <glob.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "app/command.h"
#include "core/calibration_io.h"
#include "core/clock.h"
#include "core/log.h"
#include "core/mesh_io.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "recon/finishing.h"

namespace hullcast::app {
namespace {

struct ReconstructArgs {
  std::string cameras, masks, out, stats, colour_images;
  double simplify_px = 0.5;
  double min_component_px = 0;
  double min_hole_px = 0;
  double min_component_volume_ratio = 1e-3;
  bool serial = false;
};

std::vector<std::string> Glob(const std::string& pattern) {
  std::vector<std::string> out;
  glob_t g{};
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0) {
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  }
  globfree(&g);
  std::sort(out.begin(), out.end());
  return out;
}

std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      o += buf;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

Result<std::vector<Camera>> LoadCameras(const std::vector<std::string>& files, const std::vector<cv::Mat>& masks) {
  std::vector<Camera> cams;
  for (size_t i = 0; i < files.size(); ++i) {
    CalibrationReadOptions opt;
    const size_t m = std::min(i, masks.size() - 1);
    opt.width = masks[m].cols;
    opt.height = masks[m].rows;
    HC_ASSIGN_OR_RETURN(auto cals, ReadCalibration(files[i], opt));
    for (auto& c : cals) cams.push_back(c.camera);
  }
  if (cams.size() != masks.size()) {
    return InvalidArgumentError("--cameras hold " + std::to_string(cams.size()) + " camera(s) but --masks match " +
                                std::to_string(masks.size()) + " image(s)");
  }
  for (size_t i = 0; i < cams.size(); ++i) {
    if (cams[i].width == 0 && cams[i].height == 0) {
      cams[i].width = masks[i].cols;
      cams[i].height = masks[i].rows;
    }
    if (cams[i].width != masks[i].cols || cams[i].height != masks[i].rows) {
      return InvalidArgumentError("camera " + std::to_string(i) + " is " + std::to_string(cams[i].width) + "x" +
                                  std::to_string(cams[i].height) + " but its mask is " +
                                  std::to_string(masks[i].cols) + "x" + std::to_string(masks[i].rows));
    }
    HC_RETURN_IF_ERROR(cams[i].Validate().WithContext("camera " + std::to_string(i)));
  }
  return cams;
}

int Run(const ReconstructArgs& a) {
  auto log = Log("cli");
  Stopwatch total;
  const std::vector<std::string> cam_files = Glob(a.cameras), mask_files = Glob(a.masks);
  if (cam_files.empty()) {
    std::cerr << "reconstruct: --cameras '" << a.cameras << "' matches no file\n";
    return 1;
  }
  if (mask_files.empty()) {
    std::cerr << "reconstruct: --masks '" << a.masks << "' matches no file\n";
    return 1;
  }
  Stopwatch w;
  std::vector<cv::Mat> masks;
  for (const auto& f : mask_files) {
    cv::Mat m = cv::imread(f, cv::IMREAD_GRAYSCALE);
    if (m.empty()) {
      std::cerr << "reconstruct: " << f << ": cannot read image\n";
      return 1;
    }
    masks.push_back(std::move(m));
  }
  auto cams = LoadCameras(cam_files, masks);
  if (!cams.ok()) {
    std::cerr << "reconstruct: " << cams.status().ToString() << "\n";
    return 1;
  }
  const double ms_load = w.ElapsedMs();

  w.Reset();
  recon::ContourOptions copt;
  copt.simplify_tolerance_px = a.simplify_px;
  copt.min_component_area_px = a.min_component_px;
  copt.min_hole_area_px = a.min_hole_px;
  std::vector<recon::EpvhView> views;
  size_t border_edges = 0;
  for (size_t i = 0; i < masks.size(); ++i) {
    auto c = recon::ExtractContours(masks[i], copt);
    if (!c.ok()) {
      std::cerr << "reconstruct: " << mask_files[i] << ": " << c.status().ToString() << "\n";
      return 1;
    }
    border_edges += c->summary.border_edges;
    views.push_back({(*cams)[i], std::move(c->silhouette)});
  }
  const double ms_contours = w.ElapsedMs();

  recon::EpvhOptions eopt;
  eopt.parallel = !a.serial;
  eopt.min_component_volume_ratio = a.min_component_volume_ratio;
  auto hull = recon::ComputeEpvh(views, eopt);
  if (!hull.ok()) {
    std::cerr << "reconstruct: " << hull.status().ToString() << "\n";
    return 1;
  }
  const recon::EpvhSummary& s = hull->summary;

  double ms_colour = 0;
  recon::ColourSummary cs;
  if (!a.colour_images.empty()) {
    const auto files = Glob(a.colour_images);
    if (files.size() != masks.size()) {
      std::cerr << "reconstruct: --colour-images matches " << files.size() << " file(s), expected " << masks.size()
                << "\n";
      return 1;
    }
    std::vector<cv::Mat> images;
    for (const auto& f : files) {
      images.push_back(cv::imread(f, cv::IMREAD_COLOR));
      if (images.back().empty()) {
        std::cerr << "reconstruct: " << f << ": cannot read image\n";
        return 1;
      }
    }
    auto c = recon::ColourVertices(hull->mesh, *cams, images);
    if (!c.ok()) {
      std::cerr << "reconstruct: " << c.status().ToString() << "\n";
      return 1;
    }
    cs = *c;
    ms_colour = cs.ms;
  }

  w.Reset();
  Status ws = WriteMesh(a.out, hull->mesh);
  if (!ws.ok()) {
    std::cerr << "reconstruct: " << ws.ToString() << "\n";
    return 1;
  }
  const double ms_write = w.ElapsedMs();

  const bool ok = s.closed && s.manifold;
  std::printf("%zu cameras, %zu contour vertices -> %zu vertices, %zu faces, %s, %s (EPVH %.2f ms) -> %s\n",
              s.cameras, s.contour_vertices, s.output_vertices, s.output_triangles, s.closed ? "closed" : "OPEN",
              s.manifold ? "manifold" : "NON-MANIFOLD", s.ms_total, a.out.c_str());
  for (const auto& warning : s.warnings) log->warn("{}", warning);

  if (!a.stats.empty()) {
    std::ostringstream j;
    j << "{\n";
    j << "  \"cameras\": " << s.cameras << ",\n";
    j << "  \"cameras_used\": " << s.cameras_used << ",\n";
    j << "  \"empty_views\": " << s.empty_views << ",\n";
    j << "  \"contour_vertices\": " << s.contour_vertices << ",\n";
    j << "  \"border_edges\": " << border_edges << ",\n";
    j << "  \"viewing_edges\": " << s.viewing_edges << ",\n";
    j << "  \"triple_points\": " << s.triple_points << ",\n";
    j << "  \"hull_faces\": " << s.hull_faces << ",\n";
    j << "  \"output_vertices\": " << s.output_vertices << ",\n";
    j << "  \"output_faces\": " << s.output_triangles << ",\n";
    j << "  \"closed\": " << (s.closed ? "true" : "false") << ",\n";
    j << "  \"manifold\": " << (s.manifold ? "true" : "false") << ",\n";
    j << "  \"components\": " << s.components << ",\n";
    j << "  \"dropped_components\": " << s.dropped_components << ",\n";
    j << "  \"unseen_components\": " << s.unseen_components << ",\n";
    // Views cut by the border (or empty) constrain only what they see
    // (recon/view_cone.h); a degenerate frame is recomputed with bounded cones.
    j << "  \"complement_views\": " << s.complement_views << ",\n";
    j << "  \"bounded_fallback\": " << (s.bounded_fallback ? "true" : "false") << ",\n";
    j << "  \"degenerate\": {\"epipole_at_infinity\": " << s.epipole_at_infinity
      << ", \"collinear_tests\": " << s.collinear_tests << ", \"parallel_faces\": " << s.parallel_faces
      << ", \"centre_inside_rays\": " << s.centre_inside_rays << ", \"unbounded_rays\": " << s.unbounded_rays
      << ", \"unbounded_walks\": " << s.unbounded_walks << ", \"walk_conflicts\": " << s.walk_conflicts
      << ", \"open_loops\": " << s.open_loops << ", \"forced_ears\": " << s.forced_ears << "},\n";
    if (!a.colour_images.empty()) {
      j << "  \"colour\": {\"coloured\": " << cs.coloured << ", \"unseen\": " << cs.unseen
        << ", \"rays\": " << cs.rays << ", \"mean_views\": " << cs.mean_views << "},\n";
    }
    j << "  \"ms\": {\"load\": " << ms_load << ", \"contours\": " << ms_contours << ", \"epvh_prepare\": "
      << s.ms_prepare << ", \"viewing_edges\": " << s.ms_viewing_edges << ", \"walks\": " << s.ms_walks
      << ", \"faces\": " << s.ms_faces << ", \"topology\": " << s.ms_topology << ", \"epvh_total\": " << s.ms_total
      << ", \"colour\": " << ms_colour << ", \"write\": " << ms_write << ", \"total\": " << total.ElapsedMs()
      << "},\n";
    j << "  \"warnings\": [";
    for (size_t i = 0; i < s.warnings.size(); ++i) j << (i ? ", " : "") << JsonString(s.warnings[i]);
    j << "]\n}\n";
    std::ofstream f(a.stats);
    f << j.str();
    if (!f) {
      std::cerr << "reconstruct: " << a.stats << ": cannot write\n";
      return 1;
    }
  }
  return ok ? 0 : 2;
}

RegisterCommand reg("reconstruct", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<ReconstructArgs>();
  auto* sub = root.add_subcommand("reconstruct", "exact visual hull (EPVH) of calibrated silhouettes, offline");
  sub->add_option("--cameras", args->cameras, "glob of calibration files (3x4 projection text, OpenCV YAML, studio)")
      ->required();
  sub->add_option("--masks", args->masks, "glob of mask images (foreground > 127), paired in sorted order")->required();
  sub->add_option("--out", args->out, "output mesh (.ply, .off or .obj)")->required();
  sub->add_option("--stats", args->stats, "write statistics as JSON");
  sub->add_option("--colour-images,--color-images", args->colour_images,
                  "glob of colour images: per-vertex median colour over the cameras that see it");
  sub->add_option("--simplify-px", args->simplify_px, "contour simplification tolerance in pixels")
      ->capture_default_str();
  sub->add_option("--min-component-px", args->min_component_px, "drop mask components smaller than this (pixels)");
  sub->add_option("--min-hole-px", args->min_hole_px, "fill mask holes smaller than this (pixels)");
  sub->add_option("--min-component-volume", args->min_component_volume_ratio,
                  "drop hull components below this fraction of the largest one's volume (phantoms)")
      ->capture_default_str();
  sub->add_flag("--serial", args->serial, "single-threaded EPVH");
  sub->footer("Exit status: 0 closed manifold mesh written, 2 mesh written but not closed/manifold, 1 error.");
  sub->callback([args, &ctx] { ctx.exit_code = Run(*args); });
});

}  // namespace
}  // namespace hullcast::app
