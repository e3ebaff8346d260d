// Logging with one category per stage (DESIGN.md §6). The level of each
// category comes from the config or the environment: HULLCAST_LOG="recon:debug,capture:warn"
// or HULLCAST_LOG=debug for all.
#pragma once

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace hullcast {

// Returns the logger of a category ("core", "capture", "recon", "tracking",
// "server", "sim", "cli"), creating it on first use. Thread-safe.
std::shared_ptr<spdlog::logger> Log(const std::string& category);

// Applies a level spec like "recon:debug,capture:warn" or "info" to existing and
// future loggers. Unknown levels are ignored with a warning.
void SetLogLevels(const std::string& spec);

}  // namespace hullcast
