#include "app/room.h"

#include "core/transport.h"

namespace hullcast::app {

Result<StudioConfig> LoadRoomConfig(const std::string& path, const std::string& host) {
  HC_ASSIGN_OR_RETURN(StudioConfig room, LoadStudioConfig(path));
  HC_ASSIGN_OR_RETURN(StudioConfig config, room.ForHost(host));
  HC_RETURN_IF_ERROR(transport::InstallProcessCurve(config.security).WithContext(config.source));
  return config;
}

}  // namespace hullcast::app
