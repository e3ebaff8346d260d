#include "core/log.h"

#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace hullcast {
namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<spdlog::logger>> loggers;
  std::map<std::string, spdlog::level::level_enum> levels;  // "" = default
  bool env_applied = false;
};

Registry& GetRegistry() {
  static Registry* r = new Registry();  // never destroyed: loggers outlive statics
  return *r;
}

spdlog::level::level_enum LevelFor(Registry& r, const std::string& category) {
  auto it = r.levels.find(category);
  if (it != r.levels.end()) return it->second;
  it = r.levels.find("");
  return it != r.levels.end() ? it->second : spdlog::level::info;
}

void ApplySpecLocked(Registry& r, const std::string& spec) {
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    std::string category, level = item;
    if (auto colon = item.find(':'); colon != std::string::npos) {
      category = item.substr(0, colon);
      level = item.substr(colon + 1);
    }
    const auto lvl = spdlog::level::from_str(level);
    if (lvl == spdlog::level::off && level != "off") continue;
    r.levels[category] = lvl;
  }
  for (auto& [name, logger] : r.loggers) logger->set_level(LevelFor(r, name));
}

}  // namespace

std::shared_ptr<spdlog::logger> Log(const std::string& category) {
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  if (!r.env_applied) {
    r.env_applied = true;
    if (const char* env = std::getenv("HULLCAST_LOG")) ApplySpecLocked(r, env);
  }
  auto it = r.loggers.find(category);
  if (it != r.loggers.end()) return it->second;
  auto logger = spdlog::stderr_color_mt("hullcast." + category);
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e [%n] %^%l%$ %v");
  logger->set_level(LevelFor(r, category));
  r.loggers[category] = logger;
  return logger;
}

void SetLogLevels(const std::string& spec) {
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  ApplySpecLocked(r, spec);
}

}  // namespace hullcast
