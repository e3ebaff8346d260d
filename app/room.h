// Every daemon of the room starts the same way: read the studio config, take
// the endpoints as its host sees them (hosts[].endpoints) and, when the config
// carries CURVE keys, make every socket of the process encrypted
// (core/transport.h InstallProcessCurve), so no link between hosts is left plain.
#pragma once

#include <string>

#include "core/config.h"
#include "core/status.h"

namespace hullcast::app {

// `path` empty: the embedded default room. `host` empty: room-wide endpoints.
Result<StudioConfig> LoadRoomConfig(const std::string& path, const std::string& host = "");

}  // namespace hullcast::app
