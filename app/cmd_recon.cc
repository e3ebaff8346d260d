// hullcast recon: the live recon roles of DESIGN.md §2 (recon/recon_daemon.h)
// from the studio config: assembler, workers, sequencer, or all of them as
// threads of this process. Runs until SIGINT/SIGTERM.
//
// Calibration for the workers: `recon.calibration`, else the config's
// `calibration` file; when neither names one and the config describes a
// simulated room (`sim:` section), the simulator's cameras — the same pure
// function of the sim options that `hullcast sim` serves, so both agree
// without a file.
#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>

#include "app/command.h"
#include "app/room.h"
#include "core/config.h"
#include "core/log.h"
#include "recon/recon_daemon.h"
#include "simulator/studio.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct ReconArgs {
  std::string config;
  std::string role = "all";
  int workers = 0;  // 0 = recon.workers
};

Result<std::vector<CameraCalibration>> Cameras(const StudioConfig& config, const recon::ReconOptions& options) {
  if (!options.calibration.empty() || !config.calibration.empty()) return recon::LoadReconCalibration(config, options);
  if (!config.sim.IsDefined() || !config.sim.IsMap() || config.sim.size() == 0) {
    return NotFoundError(config.source + ": no calibration file and no sim: section to take cameras from");
  }
  HC_ASSIGN_OR_RETURN(auto sim_options, sim::SimOptions::FromYaml(config.sim, config.source + ": sim"));
  HC_ASSIGN_OR_RETURN(auto studio, sim::Studio::Create(sim_options));
  std::vector<CameraCalibration> out;
  for (int i = 0; i < studio->num_cameras(); ++i) out.push_back({studio->camera_ids()[i], studio->cameras()[i]});
  Log("recon")->info("recon: cameras from the simulated room ({} cameras)", out.size());
  return out;
}

int Run(const ReconArgs& a, const CommandContext& ctx) {
  const std::string path = !a.config.empty() ? a.config : ctx.config_path;
  auto config = LoadRoomConfig(path);
  if (!config.ok()) {
    std::cerr << "hullcast recon: " << config.status().ToString() << "\n";
    return 2;
  }
  auto role = recon::ParseReconRole(a.role);
  if (!role.ok()) {
    std::cerr << "hullcast recon: " << role.status().ToString() << "\n";
    return 2;
  }
  auto options = recon::ReconOptions::FromConfig(*config);
  if (!options.ok()) {
    std::cerr << "hullcast recon: " << options.status().ToString() << "\n";
    return 2;
  }
  if (a.workers != 0) options->workers = a.workers;
  if (Status s = options->Validate(); !s.ok()) {
    std::cerr << "hullcast recon: " << s.ToString() << "\n";
    return 2;
  }
  std::vector<CameraCalibration> cameras;
  if (*role == recon::ReconRole::kWorker || *role == recon::ReconRole::kAll) {
    auto cams = Cameras(*config, *options);
    if (!cams.ok()) {
      std::cerr << "hullcast recon: " << cams.status().ToString() << "\n";
      return 2;
    }
    cameras = std::move(cams).value();
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  Log("recon")->info("recon: role {} from {}", a.role, config->source);
  if (Status s = recon::RunRecon(*config, *options, *role, cameras, g_stop); !s.ok()) {
    std::cerr << "hullcast recon: " << s.ToString() << "\n";
    return 1;
  }
  return 0;
}

RegisterCommand reg("recon", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<ReconArgs>();
  auto* sub = root.add_subcommand("recon", "live reconstruction: assembler -> EPVH workers -> sequencer");
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded room");
  sub->add_option("--role", args->role, "assembler | worker | sequencer | all (default all)")
      ->check(CLI::IsMember({"assembler", "worker", "sequencer", "all"}));
  sub->add_option("--workers", args->workers, "worker threads (default recon.workers)")->check(CLI::Range(1, 256));
  sub->callback([args, &ctx] { ctx.exit_code = Run(*args, ctx); });
});

}  // namespace
}  // namespace hullcast::app
