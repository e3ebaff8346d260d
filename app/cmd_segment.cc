// hullcast segment --meshes GLOB --out DIR: offline convex segmentation by
// visibility (§2.4–2.5) of every mesh file matching GLOB (sorted), one frame
// per file. For each input FILE it writes DIR/<stem>.ply (the mesh with a
// `segment` vertex property = the primary segment) and DIR/<stem>.json (the
// segments with their vertex lists, which may overlap, and the summary), and
// DIR/summary.json for the run. When the input carries the simulator's `part`
// labels, the Rand index and purity against them are reported too.
//
// Segment ids are per frame for now; coherent ids over time (§3, the ε-cover)
// are the next part of issue 7.
#include <glob.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/command.h"
#include "core/log.h"
#include "core/mesh_io.h"
#include "tracking/convex_segmentation.h"
#include "tracking/segmentation_metrics.h"

namespace hullcast::app {
namespace {

struct SegmentArgs {
  std::string meshes;
  std::string out;
  double target_edge = 0.0;
  size_t target_vertices = 0;
  double epsilon = 0.0;
  bool no_ply = false;
};

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

std::string SummaryJson(const tracking::SegmentationSummary& s) {
  std::ostringstream o;
  o << "{\"input_vertices\": " << s.input_vertices << ", \"input_faces\": " << s.input_faces
    << ", \"simplified_vertices\": " << s.simplified_vertices << ", \"components\": " << s.components
    << ", \"medial_nodes\": " << s.medial_nodes << ", \"viewpoints\": " << s.viewpoints
    << ", \"rejected_volumes\": " << s.rejected_volumes << ", \"segments\": " << s.segments
    << ", \"rays\": " << s.rays << ", \"filled_vertices\": " << s.filled_vertices
    << ", \"average_edge_length\": " << JsonNumber(s.average_edge_length) << ", \"epsilon\": " << JsonNumber(s.epsilon)
    << ", \"ms\": {\"simplify\": " << JsonNumber(s.ms_simplify) << ", \"interior\": " << JsonNumber(s.ms_interior)
    << ", \"graph\": " << JsonNumber(s.ms_graph) << ", \"segment\": " << JsonNumber(s.ms_segment)
    << ", \"total\": " << JsonNumber(s.ms_total) << "}, \"warnings\": [";
  for (size_t i = 0; i < s.warnings.size(); ++i) o << (i ? ", " : "") << JsonString(s.warnings[i]);
  o << "]}";
  return o.str();
}

std::vector<std::string> Glob(const std::string& pattern) {
  std::vector<std::string> out;
  glob_t g{};
  if (glob(pattern.c_str(), 0, nullptr, &g) == 0) {
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  }
  globfree(&g);
  std::sort(out.begin(), out.end());
  return out;
}

bool WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  return static_cast<bool>(f);
}

int Run(const SegmentArgs& args) {
  auto log = Log("tracking");
  tracking::SegmentationOptions options;
  if (args.target_edge > 0.0) options.target_edge_length = args.target_edge;
  if (args.target_vertices > 0) options.target_vertices = args.target_vertices;
  if (args.epsilon > 0.0) options.epsilon = args.epsilon;
  if (Status s = options.Validate(); !s.ok()) {
    std::fprintf(stderr, "segment: %s\n", s.ToString().c_str());
    return 2;
  }
  const std::vector<std::string> files = Glob(args.meshes);
  if (files.empty()) {
    std::fprintf(stderr, "segment: no file matches '%s'\n", args.meshes.c_str());
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) {
    std::fprintf(stderr, "segment: cannot create %s: %s\n", args.out.c_str(), ec.message().c_str());
    return 1;
  }
  std::ostringstream run;
  run << "{\"frames\": [";
  size_t failed = 0, done = 0;
  double total_ms = 0.0;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string& file = files[i];
    // Frames are named after their file; the parent directory joins the stem
    // when files share a name (the simulator's frames/FFFFFF/truth.ply).
    const std::filesystem::path p(file);
    std::string stem = p.stem().string();
    if (files.size() > 1 && std::count_if(files.begin(), files.end(), [&](const std::string& f) {
          return std::filesystem::path(f).stem() == p.stem();
        }) > 1) {
      stem = p.parent_path().filename().string() + "_" + stem;
    }
    auto mesh = ReadMesh(file);
    if (!mesh.ok()) {
      // Offline tool, same rule as the daemons: report the bad frame, go on.
      log->warn("segment: {}: {}", file, mesh.status().ToString());
      std::fprintf(stderr, "segment: skipping %s: %s\n", file.c_str(), mesh.status().ToString().c_str());
      ++failed;
      continue;
    }
    auto result = tracking::SegmentConvex(*mesh, options);
    if (!result.ok()) {
      std::fprintf(stderr, "segment: %s: %s\n", file.c_str(), result.status().ToString().c_str());
      ++failed;
      continue;
    }
    const tracking::SegmentationResult& r = *result;
    total_ms += r.summary.ms_total;
    std::ostringstream j;
    j << "{\"file\": " << JsonString(file) << ", \"summary\": " << SummaryJson(r.summary);
    const auto part = mesh->int_attributes.find("part");
    if (part != mesh->int_attributes.end() && part->second.size() == mesh->num_vertices()) {
      const tracking::PurityReport purity = tracking::SegmentPurity(r.segments, part->second);
      j << ", \"evaluation\": {\"rand_index\": " << JsonNumber(tracking::RandIndex(r.primary, part->second))
        << ", \"purity_mean\": " << JsonNumber(purity.mean) << ", \"purity_weighted\": " << JsonNumber(purity.weighted)
        << "}";
    }
    j << ", \"segments\": [";
    for (size_t s = 0; s < r.segments.size(); ++s) {
      const tracking::Segment& seg = r.segments[s];
      j << (s ? ", " : "") << "{\"id\": " << s << ", \"kind\": " << JsonString(tracking::SegmentKindName(seg.kind))
        << ", \"depth\": " << seg.depth << ", \"extent\": " << JsonNumber(seg.extent) << ", \"centroid\": ["
        << JsonNumber(seg.centroid.x()) << ", " << JsonNumber(seg.centroid.y()) << ", " << JsonNumber(seg.centroid.z())
        << "], \"vertex_count\": " << seg.vertices.size() << ", \"vertices\": [";
      for (size_t k = 0; k < seg.vertices.size(); ++k) j << (k ? "," : "") << seg.vertices[k].value;
      j << "]}";
    }
    j << "], \"primary\": [";
    for (size_t v = 0; v < r.primary.size(); ++v) j << (v ? "," : "") << r.primary[v];
    j << "]}\n";
    const std::filesystem::path json_path = std::filesystem::path(args.out) / (stem + ".json");
    if (!WriteText(json_path, j.str())) {
      std::fprintf(stderr, "segment: cannot write %s\n", json_path.c_str());
      return 1;
    }
    if (!args.no_ply) {
      TriangleMesh out = *mesh;
      out.int_attributes["segment"] = r.primary;
      const std::filesystem::path ply_path = std::filesystem::path(args.out) / (stem + ".ply");
      if (Status s = WritePly(ply_path.string(), out); !s.ok()) {
        std::fprintf(stderr, "segment: %s\n", s.ToString().c_str());
        return 1;
      }
    }
    for (const auto& w : r.summary.warnings) log->warn("segment: {}: {}", file, w);
    std::printf("%s: %zu segments, %zu vertices, %.1f ms%s\n", file.c_str(), r.segments.size(),
                mesh->num_vertices(), r.summary.ms_total,
                r.summary.warnings.empty() ? "" : (" (" + std::to_string(r.summary.warnings.size()) + " warnings)").c_str());
    run << (done ? ", " : "") << "{\"file\": " << JsonString(file) << ", \"output\": " << JsonString(stem)
        << ", \"segments\": " << r.segments.size() << ", \"warnings\": " << r.summary.warnings.size() << "}";
    ++done;
  }
  run << "], \"processed\": " << done << ", \"failed\": " << failed
      << ", \"mean_ms\": " << JsonNumber(done ? total_ms / done : 0.0) << "}\n";
  if (!WriteText(std::filesystem::path(args.out) / "summary.json", run.str())) {
    std::fprintf(stderr, "segment: cannot write summary.json\n");
    return 1;
  }
  return done == 0 ? 1 : 0;
}

static RegisterCommand reg("segment", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<SegmentArgs>();
  auto* sub = root.add_subcommand("segment", "offline convex segments by visibility (§2) of mesh files");
  sub->add_option("--meshes", args->meshes, "glob of mesh files (.ply/.off/.obj), one frame each, sorted")->required();
  sub->add_option("--out", args->out, "output directory (PLY with a `segment` property + JSON per frame)")->required();
  sub->add_option("--target-edge", args->target_edge, "edge length of the simplified mesh in metres (default: automatic)");
  sub->add_option("--target-vertices", args->target_vertices, "vertex count the remeshing aims at when automatic (default 2300; the result has about 0.85 x as many)");
  sub->add_option("--epsilon", args->epsilon, "convexity tolerance ε in metres (default 3 × simplified edge length)");
  sub->add_flag("--no-ply", args->no_ply, "write only the JSON files");
  sub->callback([args, &ctx] { ctx.exit_code = Run(*args); });
});

}  // namespace
}  // namespace hullcast::app
