// What kind of hull a MeshFrame carries, as the counters of the live room
// see it (recon sequencer and worker summaries, gateway metrics).
//
// EPVH reports a hull with no faces as not closed (closed needs faces,
// recon/epvh.h), which is right for the mesh but wrong for the room's
// health: an empty stage (an actor not yet in view, an empty room) is a
// valid result, not a broken hull. Counting it as "not closed" made the
// not-closed figure meaningless whenever the stage was empty, so the counters
// keep three kinds apart. Header-only: the check is two field reads.
#pragma once

#include "proto/hullcast.pb.h"

namespace hullcast::proto {

enum class HullKind { kClosed, kNotClosed, kEmpty };

// No faces: RAW with empty arrays (workers never Draco-encode an empty mesh,
// recon/worker.cc), or a Draco frame without a payload.
inline bool IsEmptyHull(const ::hullcast::v1::MeshFrame& m) {
  if (m.encoding() == ::hullcast::v1::GEOMETRY_ENCODING_DRACO) return m.draco().empty();
  return m.faces_size() == 0;
}

// kClosed: closed and manifold by the frame's stats; kNotClosed: a non-empty
// mesh that is not; kEmpty: IsEmptyHull.
inline HullKind ClassifyHull(const ::hullcast::v1::MeshFrame& m) {
  if (IsEmptyHull(m)) return HullKind::kEmpty;
  return m.stats().closed() && m.stats().manifold() ? HullKind::kClosed : HullKind::kNotClosed;
}

}  // namespace hullcast::proto
