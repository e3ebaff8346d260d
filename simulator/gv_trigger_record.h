// The trigger record of the simulated GigE Vision cameras: for every frame a
// camera produced, which trigger it answered and which scene instant it shows.
// Tests (and the capture daemon's tests) read it in process, or from its JSON
// Lines log, to check that every camera delivered the same scene instant for the
// same trigger index, and to match a received buffer by its GVSP frame id.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"

namespace hullcast::sim {

enum class TriggerSource {
  kSoftware,  // TriggerSoftware command of this camera
  kLine0,     // the studio's sync pulse on Line0 (shared by every camera)
  kFreeRun,   // TriggerMode Off: the camera's own frame clock
};
const char* TriggerSourceName(TriggerSource source);

struct TriggerEntry {
  int camera = 0;
  // Line0: the studio's sync pulse number (the same for every camera).
  // Software / free run: how many frames this camera produced in that mode before,
  // counted over the whole serve (outages included), starting at 0 — or, for a
  // software trigger with ServeOptions::trigger_clock_hz > 0, the room instant
  // of the trigger on the studio's shared clock (gv_server.h).
  int64_t trigger_index = 0;
  TriggerSource source = TriggerSource::kSoftware;
  int64_t scene_frame = 0;    // frame index given to the renderer
  double scene_time_s = 0.0;  // its scene time
  // GVSP block id of the buffer, as the receiver sees it in arv_buffer_get_frame_id
  // (16 bits; Aravis' fake camera starts near 65400 and wraps 65535 → 1).
  uint64_t frame_id = 0;
  uint64_t timestamp_ns = 0;  // GVSP timestamp as sent, jitter included
  int64_t jitter_ns = 0;      // the timestamp fault's share of it
  int generation = 0;         // 0 = first device, +1 each time it came back from an outage
  bool dropped = false;       // lost on purpose (drop fault): the receiver never sees it
  bool rendered = true;       // false when the renderer failed (the buffer is black)
  uint32_t pixel_format = 0;  // PFNC code
  int width = 0, height = 0;
  int64_t wall_ns = 0;        // when the camera filled the buffer
  // Software trigger with ServeOptions::trigger_clock_hz > 0: the room instant
  // the exposure belongs to on the room's wall-clock grid (instant n at
  // n / rate, the capture daemon's ticks with frame_id_origin wall) — the frame
  // id a receiver should give it; -1 otherwise.
  int64_t room_instant = -1;
};

class TriggerRecord {
 public:
  // Keeps the last `capacity` entries per camera (a long serve does not grow
  // without bound; 8192 = 5 minutes at 25 Hz, below the 65535 frames after which
  // GVSP block ids repeat, so FindByFrameId stays unambiguous).
  explicit TriggerRecord(int num_cameras, size_t capacity = 8192);
  ~TriggerRecord();

  int num_cameras() const { return num_cameras_; }
  void Add(const TriggerEntry& entry);
  std::vector<TriggerEntry> Entries(int camera) const;
  // Entries added so far for `camera`, including those evicted from memory.
  size_t Count(int camera) const;
  // The newest entry of `camera` whose frame id is `frame_id` (ids repeat after 65535 frames).
  std::optional<TriggerEntry> FindByFrameId(int camera, uint64_t frame_id) const;
  // Polls (no fixed sleep) until Count(camera) >= count or the timeout passes.
  bool WaitForCount(int camera, size_t count, std::chrono::milliseconds timeout) const;

  // Appends every later entry as one JSON object per line to `path` (truncates it).
  Status OpenLog(const std::string& path);
  static std::string ToJson(const TriggerEntry& entry);

 private:
  const int num_cameras_;
  const size_t capacity_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  std::vector<std::deque<TriggerEntry>> entries_;
  std::vector<size_t> counts_;
  std::ofstream log_;
};

}  // namespace hullcast::sim
