// hullcast cameras: every Aravis (GigE Vision, USB3 Vision) and V4L2 device found.
#include <iostream>

#include "app/command.h"
#include "capture/aravis_camera.h"
#include "capture/v4l2_camera.h"

namespace hullcast::app {
namespace {

int Run() {
  const auto aravis = capture::ListAravisCameras();
  const auto v4l2 = capture::ListV4l2Cameras();
  std::cout << "Aravis devices: " << aravis.size() << "\n";
  for (const auto& c : aravis) {
    std::cout << "  " << c.id << "  protocol " << c.protocol << "  address " << c.address << "  serial " << c.serial
              << "  " << c.vendor << " " << c.model << "\n";
  }
  std::cout << "V4L2 capture devices: " << v4l2.size() << "\n";
  for (const auto& c : v4l2) {
    std::cout << "  " << c.id << "  driver " << c.protocol << "  " << c.model << "  bus " << c.serial << "\n";
  }
  return 0;
}

RegisterCommand reg("cameras", [](CLI::App& root, CommandContext& ctx) {
  auto* sub = root.add_subcommand("cameras", "list Aravis and V4L2 camera devices");
  sub->callback([&ctx] { ctx.exit_code = Run(); });
});

}  // namespace
}  // namespace hullcast::app
