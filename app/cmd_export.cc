// hullcast export --recording DIR [--frames A:B] --format ply|obj|glb --out DIR
// (server/export.h): the recorded mesh frames with ids A..B (inclusive; "A:"
// to the end, default all) as frame-<id>.<ext>. Exit 0 when at least one
// frame was written, 1 when none, 2 on bad options or an unreadable recording.
#include <iostream>

#include "app/command.h"
#include "server/export.h"

namespace hullcast::app {
namespace {

struct ExportArgs {
  std::string recording, frames, format = "ply", out;
};

int RunExport(const ExportArgs& a) {
  server::ExportOptions o;
  o.recording_dir = a.recording;
  o.out_dir = a.out;
  auto format = server::ParseExportFormat(a.format);
  if (!format.ok()) {
    std::cerr << "hullcast export: " << format.status().ToString() << "\n";
    return 2;
  }
  o.format = *format;
  if (!a.frames.empty()) {
    const auto colon = a.frames.find(':');
    try {
      if (colon == std::string::npos) {
        o.first_frame = o.last_frame = std::stoull(a.frames);
      } else {
        if (colon > 0) o.first_frame = std::stoull(a.frames.substr(0, colon));
        if (colon + 1 < a.frames.size()) o.last_frame = std::stoull(a.frames.substr(colon + 1));
      }
    } catch (const std::exception&) {
      std::cerr << "hullcast export: --frames wants A:B, A: or A (frame ids), got '" << a.frames << "'\n";
      return 2;
    }
  }
  auto s = server::ExportRecording(o);
  if (!s.ok()) {
    std::cerr << "hullcast export: " << s.status().ToString() << "\n";
    return 2;
  }
  std::cout << "exported " << s->exported << " frame(s) to " << a.out << " (" << s->failed << " failed)\n";
  return s->exported > 0 ? 0 : 1;
}

RegisterCommand reg("export", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<ExportArgs>();
  auto* sub = root.add_subcommand("export", "write recorded mesh frames as PLY, OBJ or glTF binary (GLB)");
  sub->add_option("--recording", args->recording, "recording directory")->required();
  sub->add_option("--frames", args->frames, "frame ids A:B (inclusive), A: or A; default all");
  sub->add_option("--format", args->format, "ply, obj or glb (default ply)");
  sub->add_option("--out", args->out, "output directory (created)")->required();
  sub->callback([args, &ctx] { ctx.exit_code = RunExport(*args); });
});

}  // namespace
}  // namespace hullcast::app
