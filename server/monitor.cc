#include "server/monitor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/clock.h"
#include "core/transport.h"
#include "proto/messages.h"
#include "server/ws_frame.h"

namespace hullcast::server {
namespace {

void AddStageLatencies(const proto::v1::StageTimes& t, int64_t last_ns, const char* last_name, MessageInfo* info) {
  const std::pair<const char*, int64_t> chain[] = {
      {"trigger", t.trigger_wall_ns()},         {"capture", t.capture_wall_ns()},
      {"assembled", t.assembled_wall_ns()},     {"recon_start", t.recon_start_wall_ns()},
      {"recon_end", t.recon_end_wall_ns()},     {"published", t.published_wall_ns()},
      {last_name, last_ns}};
  const std::pair<const char*, int64_t>* prev = nullptr;
  const std::pair<const char*, int64_t>* first = nullptr;
  for (const auto& stage : chain) {
    if (stage.second <= 0) continue;
    if (!first) first = &stage;
    if (prev) info->latencies_ms.emplace_back(std::string(prev->first) + "_to_" + stage.first,
                                              (stage.second - prev->second) * 1e-6);
    prev = &stage;
  }
  if (first && prev && first != prev) info->latencies_ms.emplace_back("end_to_end", (prev->second - first->second) * 1e-6);
}

std::string Fixed(double v, int digits = 2) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

Status MonitorOptions::Validate() const {
  if (endpoint.empty()) return InvalidArgumentError("monitor: --endpoint is required");
  if (period.count() <= 0) return InvalidArgumentError("monitor: period must be > 0");
  if (timeout.count() < 0) return InvalidArgumentError("monitor: timeout must be >= 0");
  return Status::Ok();
}

MessageInfo DescribeMessage(std::string_view topic, std::string_view payload, int64_t received_wall_ns) {
  MessageInfo info;
  info.topic = std::string(topic);
  info.bytes = payload.size();
  info.received_wall_ns = received_wall_ns;
  auto fail = [&](const Status& s) {
    info.error = s.ToString();
    return info;
  };
  if (topic == "mesh") {
    auto m = proto::ParseMessage<proto::v1::MeshFrame>(payload);
    if (!m.ok()) return fail(m.status());
    const auto& f = m.value();
    info.parsed = info.has_frame_id = true;
    info.frame_id = f.frame_id();
    info.encoding = f.encoding() == proto::v1::GEOMETRY_ENCODING_DRACO ? "draco" : "raw";
    info.vertices = f.vertices_size() / 3;
    info.faces = f.faces_size() / 3;
    AddStageLatencies(f.times(), received_wall_ns, "received", &info);
  } else if (topic == "track") {
    auto m = proto::ParseMessage<proto::v1::TrackFrame>(payload);
    if (!m.ok()) return fail(m.status());
    info.parsed = info.has_frame_id = true;
    info.frame_id = m.value().frame_id();
    info.vertices = m.value().vertex_count();
    proto::v1::StageTimes t = m.value().mesh_times();
    // tracked_wall_ns follows published in the chain: add it as an extra step.
    AddStageLatencies(t, m.value().tracked_wall_ns(), "tracked", &info);
    if (m.value().tracked_wall_ns() > 0)
      info.latencies_ms.emplace_back("tracked_to_received", (received_wall_ns - m.value().tracked_wall_ns()) * 1e-6);
  } else if (topic == "health") {
    auto m = proto::ParseMessage<proto::v1::Health>(payload);
    if (!m.ok()) return fail(m.status());
    info.parsed = true;
    if (m.value().wall_ns() > 0) {
      info.latencies_ms.emplace_back("reported_to_received", (received_wall_ns - m.value().wall_ns()) * 1e-6);
      info.latencies_ms.emplace_back("end_to_end", (received_wall_ns - m.value().wall_ns()) * 1e-6);
    }
  } else if (topic == "calibration") {
    auto m = proto::ParseMessage<proto::v1::Calibration>(payload);
    if (!m.ok()) return fail(m.status());
    info.parsed = true;
  }
  return info;
}

std::string MessageInfoJson(const MessageInfo& info) {
  std::ostringstream j;
  j << "{\"topic\":\"" << JsonEscape(info.topic) << "\",\"bytes\":" << info.bytes
    << ",\"received_wall_ns\":" << info.received_wall_ns << ",\"parsed\":" << (info.parsed ? "true" : "false");
  if (info.has_frame_id) j << ",\"frame_id\":" << info.frame_id;
  if (!info.encoding.empty()) j << ",\"encoding\":\"" << info.encoding << "\"";
  if (info.vertices) j << ",\"vertices\":" << info.vertices;
  if (info.faces) j << ",\"faces\":" << info.faces;
  if (!info.error.empty()) j << ",\"error\":\"" << JsonEscape(info.error) << "\"";
  j << ",\"latency_ms\":{";
  for (size_t i = 0; i < info.latencies_ms.size(); ++i)
    j << (i ? "," : "") << "\"" << info.latencies_ms[i].first << "\":" << Fixed(info.latencies_ms[i].second, 3);
  j << "}}";
  return j.str();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  const size_t rank = static_cast<size_t>(std::ceil(std::clamp(p, 0.0, 1.0) * v.size()));
  const size_t k = rank == 0 ? 0 : rank - 1;
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

void StreamStats::Add(const MessageInfo& info) {
  ++total_;
  ++period_count_;
  period_bytes_ += info.bytes;
  max_bytes_ = std::max<uint64_t>(max_bytes_, info.bytes);
  if (!info.error.empty()) ++errors_;
  if (info.has_frame_id) {
    if (have_last_ && info.frame_id > last_frame_id_ + 1) gaps_ += info.frame_id - last_frame_id_ - 1;
    have_last_ = true;
    last_frame_id_ = info.frame_id;
  }
  for (const auto& [name, ms] : info.latencies_ms)
    if (name == "end_to_end") end_to_end_ms_.push_back(ms);
}

std::string StreamStats::ReportLine(const std::string& topic, double seconds) {
  std::ostringstream line;
  line << topic << ": " << Fixed(seconds > 0 ? period_count_ / seconds : 0, 1) << " fps";
  if (!end_to_end_ms_.empty()) {
    line << "  latency p50 " << Fixed(Percentile(end_to_end_ms_, 0.5)) << " p95 "
         << Fixed(Percentile(end_to_end_ms_, 0.95)) << " p99 " << Fixed(Percentile(end_to_end_ms_, 0.99)) << " ms";
  }
  line << "  size mean " << Fixed(period_count_ ? period_bytes_ / 1024.0 / period_count_ : 0, 1) << " KiB max "
       << Fixed(max_bytes_ / 1024.0, 1) << " KiB  frame-id gaps " << gaps_ << "  errors " << errors_ << "  total "
       << total_;
  period_count_ = period_bytes_ = max_bytes_ = 0;
  end_to_end_ms_.clear();
  return line.str();
}

Status RunMonitor(const MonitorOptions& options, std::ostream& out, const std::atomic<bool>& stop) {
  HC_RETURN_IF_ERROR(options.Validate());
  auto endpoint = transport::Endpoint::Parse(options.endpoint, transport::Attach::kConnect);
  if (!endpoint.ok()) return endpoint.status().WithContext("monitor: endpoint '" + options.endpoint + "'");
  transport::SocketOptions so;
  so.recv_hwm = 1000;
  so.subscriptions = options.topics.empty() ? std::vector<std::string>{""} : options.topics;
  auto socket = transport::MakeSocket(zmq::socket_type::sub, endpoint.value(), so);
  if (!socket.ok()) return socket.status().WithContext("monitor: endpoint '" + options.endpoint + "'");
  transport::RouteProtobufLogs();

  std::map<std::string, StreamStats> streams;
  uint64_t received = 0;
  int64_t last_message = MonotonicNanos();
  int64_t period_start = MonotonicNanos();
  auto report = [&](bool final_report) {
    const int64_t now = MonotonicNanos();
    const double seconds = (now - period_start) * 1e-9;
    if (!options.json && (final_report || seconds * 1000 >= options.period.count())) {
      for (auto& [topic, s] : streams) out << s.ReportLine(topic, seconds) << "\n";
      out.flush();
      period_start = now;
    }
  };
  while (!stop.load()) {
    auto r = transport::Receive(socket.value(), std::chrono::milliseconds(50));
    if (!r.ok()) {
      if (r.status().code() != StatusCode::kDeadlineExceeded) {
        // A malformed multipart message: count it on a pseudo stream, go on.
        MessageInfo bad;
        bad.topic = "(malformed)";
        bad.error = r.status().ToString();
        streams[bad.topic].Add(bad);
        if (options.json) out << MessageInfoJson(bad) << "\n";
      }
      if (options.timeout.count() > 0 && (MonotonicNanos() - last_message) * 1e-6 > options.timeout.count()) {
        report(true);
        return DeadlineExceededError("monitor: no message from " + options.endpoint + " within " +
                                     std::to_string(options.timeout.count()) + " ms (" + std::to_string(received) +
                                     " received)");
      }
      report(false);
      continue;
    }
    last_message = MonotonicNanos();
    const MessageInfo info = DescribeMessage(r.value().topic, r.value().bytes(), WallNanos());
    streams[info.topic].Add(info);
    ++received;
    if (options.json) {
      out << MessageInfoJson(info) << "\n";
      out.flush();
    }
    if (options.count > 0 && received >= options.count) {
      report(true);
      return Status::Ok();
    }
    report(false);
  }
  report(true);
  return Status::Ok();
}

}  // namespace hullcast::server
