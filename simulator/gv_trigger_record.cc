#include "simulator/gv_trigger_record.h"

#include <cstdio>

namespace hullcast::sim {

const char* TriggerSourceName(TriggerSource source) {
  switch (source) {
    case TriggerSource::kSoftware: return "software";
    case TriggerSource::kLine0: return "line0";
    case TriggerSource::kFreeRun: return "free_run";
  }
  return "unknown";
}

TriggerRecord::TriggerRecord(int num_cameras, size_t capacity)
    : num_cameras_(num_cameras), capacity_(capacity), entries_(num_cameras), counts_(num_cameras, 0) {}

TriggerRecord::~TriggerRecord() = default;

void TriggerRecord::Add(const TriggerEntry& entry) {
  if (entry.camera < 0 || entry.camera >= num_cameras_) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto& q = entries_[entry.camera];
    q.push_back(entry);
    if (q.size() > capacity_) q.pop_front();
    ++counts_[entry.camera];
    if (log_.is_open()) {
      log_ << ToJson(entry) << '\n';
      log_.flush();  // readers (tests, tail -f) see each frame as it happens
    }
  }
  cv_.notify_all();
}

std::vector<TriggerEntry> TriggerRecord::Entries(int camera) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (camera < 0 || camera >= num_cameras_) return {};
  return {entries_[camera].begin(), entries_[camera].end()};
}

size_t TriggerRecord::Count(int camera) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (camera < 0 || camera >= num_cameras_) return 0;
  return counts_[camera];
}

std::optional<TriggerEntry> TriggerRecord::FindByFrameId(int camera, uint64_t frame_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (camera < 0 || camera >= num_cameras_) return std::nullopt;
  const auto& q = entries_[camera];
  for (auto it = q.rbegin(); it != q.rend(); ++it) {
    if (it->frame_id == frame_id) return *it;
  }
  return std::nullopt;
}

bool TriggerRecord::WaitForCount(int camera, size_t count, std::chrono::milliseconds timeout) const {
  if (camera < 0 || camera >= num_cameras_) return false;
  std::unique_lock<std::mutex> lock(mu_);
  return cv_.wait_for(lock, timeout, [&] { return counts_[camera] >= count; });
}

Status TriggerRecord::OpenLog(const std::string& path) {
  std::lock_guard<std::mutex> lock(mu_);
  if (log_.is_open()) log_.close();
  log_.open(path, std::ios::out | std::ios::trunc);
  if (!log_) return IoError(path + ": cannot open the trigger log for writing");
  return Status::Ok();
}

std::string TriggerRecord::ToJson(const TriggerEntry& e) {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "{\"camera\":%d,\"trigger_index\":%lld,\"source\":\"%s\",\"scene_frame\":%lld,"
                "\"scene_time_s\":%.9g,\"frame_id\":%llu,\"timestamp_ns\":%llu,\"jitter_ns\":%lld,"
                "\"generation\":%d,\"dropped\":%s,\"rendered\":%s,\"pixel_format\":%u,\"width\":%d,"
                "\"height\":%d,\"wall_ns\":%lld,\"room_instant\":%lld}",
                e.camera, static_cast<long long>(e.trigger_index), TriggerSourceName(e.source),
                static_cast<long long>(e.scene_frame), e.scene_time_s, static_cast<unsigned long long>(e.frame_id),
                static_cast<unsigned long long>(e.timestamp_ns), static_cast<long long>(e.jitter_ns), e.generation,
                e.dropped ? "true" : "false", e.rendered ? "true" : "false", e.pixel_format, e.width, e.height,
                static_cast<long long>(e.wall_ns), static_cast<long long>(e.room_instant));
  return buf;
}

}  // namespace hullcast::sim
