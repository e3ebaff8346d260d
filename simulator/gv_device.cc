#include "simulator/gv_device.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include <arv.h>

#include "core/clock.h"
#include "core/log.h"

namespace hullcast::sim {
namespace {

// GigE Vision 2.0: GVCP (§15–16) and GVSP (§24–25).
constexpr uint16_t kGvcpPort = 3956;
constexpr uint8_t kGvcpKey = 0x42;            // first byte of every command
constexpr size_t kGvcpHeader = 8;             // key/status, flags, command, length, id
enum : uint16_t {
  kDiscoveryCmd = 0x0002,
  kDiscoveryAck = 0x0003,
  kPacketResendCmd = 0x0040,
  kReadRegCmd = 0x0080,
  kReadRegAck = 0x0081,
  kWriteRegCmd = 0x0082,
  kWriteRegAck = 0x0083,
  kReadMemCmd = 0x0084,
  kReadMemAck = 0x0085,
  kWriteMemCmd = 0x0086,
  kWriteMemAck = 0x0087,
};
constexpr uint32_t kDiscoveryDataSize = 0xf8;           // bootstrap registers 0x0000..0x00f7
constexpr uint32_t kRegControlChannelPrivilege = 0x0a00;
constexpr uint32_t kRegStreamChannel0PacketSize = 0x0d04;  // low 16 bits: bytes per packet, headers included
constexpr size_t kGvspHeader = 8;                          // status, block id, format << 24 | packet id
constexpr size_t kGvspOverhead = 20 + 8 + kGvspHeader;     // IP + UDP + GVSP header
enum : uint8_t { kGvspLeader = 1, kGvspTrailer = 2, kGvspPayload = 3 };
constexpr uint16_t kGvspPayloadImage = 0x0001;
constexpr size_t kMaxDatagram = 65536;
// Longest sleep without an event: nothing needs it (stop and outside register
// writes come through the wake fd), it only bounds the damage of a missed wake.
constexpr int64_t kIdleWakeUs = 100'000;
// Software triggers that may wait behind the frame being sent (GvDevice::Answer).
constexpr size_t kMaxWaitingTriggers = 1;

void Put16(uint8_t* p, uint16_t v) {
  v = htons(v);
  std::memcpy(p, &v, 2);
}
void Put32(uint8_t* p, uint32_t v) {
  v = htonl(v);
  std::memcpy(p, &v, 4);
}
uint16_t Get16(const uint8_t* p) {
  uint16_t v;
  std::memcpy(&v, p, 2);
  return ntohs(v);
}
uint32_t Get32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return ntohl(v);
}

Result<int> UdpSocket(in_addr address, uint16_t port, bool shared, bool blocking) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | (blocking ? 0 : SOCK_NONBLOCK), 0);
  if (fd < 0) return IoError(std::string("socket: ") + std::strerror(errno));
  const int one = 1;
  if (shared) setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  // Kernel receive stamps (CLOCK_REALTIME): a TriggerSoftware command is
  // dated when it reached the device, not when this thread (busy filling the
  // previous frame) got to it.
  setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one));
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(port);
  sa.sin_addr = address;
  if (bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)) != 0) {
    const int e = errno;
    close(fd);
    char text[INET_ADDRSTRLEN];
    inet_ntop(AF_INET, &address, text, sizeof(text));
    return UnavailableError(std::string("bind ") + text + ":" + std::to_string(port) + ": " + std::strerror(e));
  }
  return fd;
}

}  // namespace

Result<std::unique_ptr<GvDevice>> GvDevice::Start(const std::string& address, const std::string& serial) {
  in_addr a{};
  if (inet_pton(AF_INET, address.c_str(), &a) != 1) return InvalidArgumentError("'" + address + "' is not an IPv4 address");
  std::unique_ptr<GvDevice> d(new GvDevice());
  HC_ASSIGN_OR_RETURN(d->gvcp_fd_, UdpSocket(a, kGvcpPort, false, false));
  // Blocking, as the fake camera's: a frame's packets leave back to back and a
  // full socket buffer waits instead of losing the rest of the frame.
  HC_ASSIGN_OR_RETURN(d->gvsp_fd_, UdpSocket(a, 0, false, true));
  in_addr broadcast{};
  broadcast.s_addr = htonl(INADDR_BROADCAST);
  // Global discovery (arv_update_device_list); optional: a receiver that knows
  // the address (the capture daemon, the tests) opens the device directly.
  auto discovery = UdpSocket(broadcast, kGvcpPort, true, false);
  if (discovery.ok()) {
    d->discovery_fd_ = *discovery;
  } else {
    Log("sim")->debug("{}: no global discovery socket: {}", address, discovery.status().ToString());
  }
  d->wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (d->wake_fd_ < 0) return IoError(std::string("eventfd: ") + std::strerror(errno));
  d->fake_ = arv_fake_camera_new_full(serial.c_str(), nullptr);
  if (d->fake_ == nullptr) return InternalError(address + ": arv_fake_camera_new_full failed (serial '" + serial + "')");
  GInetAddress* inet = g_inet_address_new_from_string(address.c_str());
  arv_fake_camera_set_inet_address(d->fake_, inet);  // the discovery data's current IP
  g_object_unref(inet);
  GvDevice* raw = d.get();
  // Named, so per-thread CPU (latency bench, top -H) tells GVCP from GVSP.
  d->thread_ = std::thread([raw] {
    pthread_setname_np(pthread_self(), "gv-gvcp");
    raw->Loop();
  });
  d->stream_thread_ = std::thread([raw] {
    pthread_setname_np(pthread_self(), "gv-stream");
    raw->StreamLoop();
  });
  return d;
}

GvDevice::~GvDevice() {
  stop_ = true;
  Wake();
  if (thread_.joinable()) thread_.join();
  if (stream_thread_.joinable()) stream_thread_.join();
  if (buffer_ != nullptr) g_object_unref(buffer_);
  for (int fd : {gvcp_fd_, discovery_fd_, gvsp_fd_, wake_fd_}) {
    if (fd >= 0) close(fd);
  }
  if (fake_ != nullptr) g_object_unref(fake_);
}

void GvDevice::Wake() {
  if (wake_fd_ >= 0) {
    const uint64_t one = 1;
    (void)!write(wake_fd_, &one, sizeof(one));
  }
  Kick();
}

GvDeviceCounters GvDevice::counters() const {
  std::lock_guard<std::mutex> lock(counters_mu_);
  return counters_;
}

void GvDevice::Loop() {
  while (!stop_.load()) {
    const int64_t wait_us = kIdleWakeUs;
    pollfd fds[3];
    nfds_t n = 0;
    fds[n++] = {wake_fd_, POLLIN, 0};
    fds[n++] = {gvcp_fd_, POLLIN, 0};
    if (discovery_fd_ >= 0) fds[n++] = {discovery_fd_, POLLIN, 0};
    // ppoll takes a timespec: no rounding of the wait to whole milliseconds,
    // so no busy loop over the remainder.
    const timespec timeout{static_cast<time_t>(wait_us / 1'000'000), static_cast<long>(wait_us % 1'000'000) * 1000};
    const int r = ppoll(fds, n, &timeout, nullptr);
    if (r < 0 && errno != EINTR) {
      Log("sim")->error("GigE Vision device: ppoll: {}", std::strerror(errno));
      break;
    }
    if (r > 0) {
      if (fds[0].revents & POLLIN) {
        uint64_t count = 0;
        (void)!read(wake_fd_, &count, sizeof(count));
      }
      if (fds[1].revents & POLLIN) HandleGvcp(gvcp_fd_);
      if (n > 2 && (fds[2].revents & POLLIN)) HandleGvcp(discovery_fd_);
    }
    Kick();  // registers may have changed: the stream thread looks
  }
}

void GvDevice::Kick() {
  {
    std::lock_guard<std::mutex> lock(stream_mu_);
    kicked_ = true;
  }
  stream_cv_.notify_one();
}

// Frames leave from their own thread: filling one (the fill callback may wait
// for a render) must not hold back the GVCP acks — a receiver's trigger write
// blocks until its ack, and would miss its next trigger.
void GvDevice::StreamLoop() {
  while (!stop_.load()) {
    {
      std::unique_lock<std::mutex> lock(stream_mu_);
      const auto wake = [&] { return stop_.load() || kicked_ || !queued_trigger_ns_.empty(); };
      if (next_free_run_us_ > 0) {
        const int64_t wait_us = std::clamp<int64_t>(next_free_run_us_ - g_get_real_time(), 0, kIdleWakeUs);
        stream_cv_.wait_for(lock, std::chrono::microseconds(wait_us), wake);
      } else {
        stream_cv_.wait_for(lock, std::chrono::microseconds(kIdleWakeUs), wake);
      }
      kicked_ = false;
    }
    if (!stop_.load()) UpdateStream();
  }
}

void GvDevice::HandleGvcp(int fd) {
  std::vector<uint8_t> in(kMaxDatagram);
  for (;;) {
    sockaddr_in from{};
    iovec iov{in.data(), in.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof(from);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t got = recvmsg(fd, &msg, 0);
    if (got < 0) return;  // EAGAIN: drained
    const socklen_t from_len = msg.msg_namelen;
    received_ns_ = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        received_ns_ = static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      }
    }
    if (static_cast<size_t>(got) < kGvcpHeader || in[0] != kGvcpKey) continue;
    {
      std::lock_guard<std::mutex> lock(counters_mu_);
      ++counters_.gvcp_packets;
    }
    Answer(fd, in.data(), static_cast<size_t>(got), &from, from_len);
  }
}

void GvDevice::Answer(int fd, const uint8_t* packet, size_t size, const void* from_ptr, unsigned from_len) {
  const auto& from = *static_cast<const sockaddr_in*>(from_ptr);
  const uint16_t command = Get16(packet + 2);
  const size_t length = std::min<size_t>(Get16(packet + 4), size - kGvcpHeader);
  const uint16_t id = Get16(packet + 6);
  const uint8_t* data = packet + kGvcpHeader;

  // Control channel privilege (GigE Vision §19.1, as Aravis' fake camera does
  // it): one controller at a time; it keeps control while it talks to the
  // device within the heartbeat timeout, and only it may write.
  const int64_t now_us = g_get_real_time();
  bool write_access = true;
  if (has_controller_) {
    if ((now_us - controller_time_us_) / 1000 > arv_fake_camera_get_heartbeat_timeout(fake_)) {
      has_controller_ = false;
      arv_fake_camera_set_control_channel_privilege(fake_, 0);
      Log("sim")->debug("GigE Vision device: controller heartbeat timeout");
    } else {
      write_access = from.sin_addr.s_addr == controller_ip_ && from.sin_port == controller_port_;
    }
  }

  std::vector<uint8_t> ack;
  auto start_ack = [&](uint16_t ack_command, size_t ack_length) {
    ack.assign(kGvcpHeader + ack_length, 0);
    Put16(ack.data(), 0x0000);  // status: success
    Put16(ack.data() + 2, ack_command);
    Put16(ack.data() + 4, static_cast<uint16_t>(ack_length));
    Put16(ack.data() + 6, id);
  };
  switch (command) {
    case kDiscoveryCmd:
      start_ack(kDiscoveryAck, kDiscoveryDataSize);
      arv_fake_camera_read_memory(fake_, 0, kDiscoveryDataSize, ack.data() + kGvcpHeader);
      break;
    case kReadRegCmd: {
      const size_t count = length / 4;
      start_ack(kReadRegAck, 4 * count);
      for (size_t i = 0; i < count; ++i) {
        const uint32_t address = Get32(data + 4 * i);
        guint32 value = 0;
        arv_fake_camera_read_register(fake_, address, &value);
        Put32(ack.data() + kGvcpHeader + 4 * i, value);
        if (address == kRegControlChannelPrivilege) controller_time_us_ = now_us;  // the heartbeat
      }
      break;
    }
    case kWriteRegCmd: {
      if (!write_access) break;  // not the controller: no ack (the fake camera's rule)
      const size_t count = length / 8;
      for (size_t i = 0; i < count; ++i) {
        const uint32_t address = Get32(data + 8 * i), value = Get32(data + 8 * i + 4);
        if (address != ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE || value == 0) {
          arv_fake_camera_write_register(fake_, address, value);
          continue;
        }
        // A TriggerSoftware command only goes into the queue; the fake
        // camera's register is left to outside writes (the Line0 emulation).
        // Writing it too armed a second frame whenever the stream thread saw
        // the register before the queued command (it takes an armed register
        // with an empty queue for Line0), and for every Aravis retry of a
        // command whose ack came late (a retry is not queued but re-armed the
        // register): two frames and trigger indices for one command.
        std::lock_guard<std::mutex> lock(stream_mu_);
        // Each TriggerSoftware command is one exposure, also when it arrives
        // while the previous frame is still being sent — but while another
        // one already waits behind that frame the sensor is busy and, as a
        // real camera's overtrigger, the command is ignored (no frame, no
        // block id): a host whose frames fall behind gets fewer, never
        // ever-later ones. Aravis' retries of one command carry the same
        // request id and count once.
        if (!(has_last_trigger_id_ && id == last_trigger_id_)) {
          has_last_trigger_id_ = true;
          last_trigger_id_ = id;
          if (queued_trigger_ns_.size() >= kMaxWaitingTriggers) {
            std::lock_guard<std::mutex> counters_lock(counters_mu_);
            ++counters_.triggers_ignored;
          } else {
            // The exposure starts now (a triggered sensor does not wait for
            // the previous frame's transfer): the frame carries this instant.
            queued_trigger_ns_.push_back(received_ns_ != 0 ? received_ns_ : WallNanos());
          }
        }
      }
      start_ack(kWriteRegAck, 4);
      Put32(ack.data() + kGvcpHeader, static_cast<uint32_t>(count));  // reserved | index of registers written
      break;
    }
    case kReadMemCmd: {
      if (length < 8) break;
      const uint32_t address = Get32(data);
      const uint32_t count = Get32(data + 4) & 0xffff;
      start_ack(kReadMemAck, 4 + count);
      Put32(ack.data() + kGvcpHeader, address);
      arv_fake_camera_read_memory(fake_, address, count, ack.data() + kGvcpHeader + 4);
      break;
    }
    case kWriteMemCmd: {
      if (!write_access || length < 4) break;
      const uint32_t address = Get32(data);
      arv_fake_camera_write_memory(fake_, address, static_cast<guint32>(length - 4), data + 4);
      start_ack(kWriteMemAck, 4);
      Put32(ack.data() + kGvcpHeader, static_cast<uint32_t>(length - 4));  // reserved | bytes written
      break;
    }
    case kPacketResendCmd:  // not implemented (nor by the fake camera): a lost packet stays lost
    default:
      break;
  }
  if (!ack.empty()) {
    // Acks leave from the GVCP socket (the discovery socket is bound to the
    // broadcast address and cannot be a source).
    (void)sendto(fd == discovery_fd_ ? gvcp_fd_ : fd, ack.data(), ack.size(), 0,
                 static_cast<const sockaddr*>(from_ptr), from_len);
  }
  const guint32 privilege = arv_fake_camera_get_control_channel_privilege(fake_);
  if (!has_controller_ && privilege != 0) {
    has_controller_ = true;
    controller_ip_ = from.sin_addr.s_addr;
    controller_port_ = from.sin_port;
    controller_time_us_ = now_us;
  } else if (has_controller_ && privilege == 0) {
    has_controller_ = false;
    controller_time_us_ = now_us;
  }
}

void GvDevice::UpdateStream() {
  const bool on = arv_fake_camera_get_control_channel_privilege(fake_) != 0 &&
                  arv_fake_camera_get_acquisition_status(fake_) != 0;
  if (!on) {
    {
      std::lock_guard<std::mutex> lock(stream_mu_);
      queued_trigger_ns_.clear();
    }
    if (streaming_) {
      g_object_unref(buffer_);
      buffer_ = nullptr;
      streaming_ = false;
    }
    next_free_run_us_ = 0;
    return;
  }
  if (!streaming_) {
    // The image size is the payload of the registers at stream start, as on
    // the fake camera (a region change needs AcquisitionStop/Start).
    payload_ = arv_fake_camera_get_payload(fake_);
    buffer_ = arv_buffer_new(payload_, nullptr);
    streaming_ = true;
    next_free_run_us_ = 0;
  }
  if (arv_fake_camera_is_in_software_trigger_mode(fake_)) {
    next_free_run_us_ = 0;
    // One frame per TriggerSoftware command (counted above), or one for the
    // register when it was set from outside (the Line0 emulation).
    bool armed = false, any = false;
    {
      std::lock_guard<std::mutex> lock(stream_mu_);
      armed = arv_fake_camera_check_and_acknowledge_software_trigger(fake_);
      any = !queued_trigger_ns_.empty();
    }
    if (!any && armed) {
      answering_trigger_ns_ = 0;
      SendFrame();
    }
    while (!stop_.load()) {
      {
        std::lock_guard<std::mutex> lock(stream_mu_);
        if (queued_trigger_ns_.empty()) break;
        answering_trigger_ns_ = queued_trigger_ns_.front();
        queued_trigger_ns_.pop_front();
      }
      SendFrame();
      if (arv_fake_camera_get_acquisition_status(fake_) == 0) break;
    }
    answering_trigger_ns_ = 0;
  } else if (arv_fake_camera_is_in_free_running_mode(fake_)) {
    // The fake camera's frame clock: AcquisitionFramePeriod on wall-clock multiples.
    guint64 next = 0;
    if (next_free_run_us_ == 0) {
      arv_fake_camera_get_sleep_time_for_next_frame(fake_, &next);
      next_free_run_us_ = static_cast<int64_t>(next);
    }
    if (g_get_real_time() >= next_free_run_us_) {
      SendFrame();
      arv_fake_camera_get_sleep_time_for_next_frame(fake_, &next);
      next_free_run_us_ = static_cast<int64_t>(next);
    }
  } else {
    next_free_run_us_ = 0;  // Line0 without a pulse: nothing to send
  }
}

void GvDevice::SendFrame() {
  guint32 packet_size = 0;
  dropping_ = false;
  arv_fake_camera_fill_buffer(fake_, buffer_, &packet_size);  // runs the fill-pattern callback
  if (dropping_) {
    std::lock_guard<std::mutex> lock(counters_mu_);
    ++counters_.frames_dropped;
    return;
  }
  GSocketAddress* destination = arv_fake_camera_get_stream_address(fake_);
  sockaddr_in to{};
  const bool ok = destination != nullptr && g_socket_address_to_native(destination, &to, sizeof(to), nullptr);
  if (destination != nullptr) g_object_unref(destination);
  if (!ok || to.sin_port == 0) return;  // no stream channel configured

  guint32 scps = 0;
  arv_fake_camera_read_register(fake_, kRegStreamChannel0PacketSize, &scps);
  size_t gv_packet_size = scps & 0xffff;
  if (gv_packet_size == 0) gv_packet_size = packet_size;
  gv_packet_size = std::clamp<size_t>(gv_packet_size, kGvspOverhead + 4, kMaxDatagram - 28);
  const size_t block = gv_packet_size - kGvspOverhead;

  const uint16_t block_id = static_cast<uint16_t>(arv_buffer_get_frame_id(buffer_));
  const uint64_t timestamp = arv_buffer_get_timestamp(buffer_);
  gint x = 0, y = 0, w = 0, h = 0;
  arv_buffer_get_image_region(buffer_, &x, &y, &w, &h);
  const uint32_t pixel_format = static_cast<uint32_t>(arv_buffer_get_image_pixel_format(buffer_));
  size_t ignored = 0;
  const auto* image = static_cast<const uint8_t*>(arv_buffer_get_data(buffer_, &ignored));

  // One sendmmsg for the whole frame: each datagram is its 8-byte GVSP header
  // (a slot of headers_) plus, for payload packets, a pointer into the image
  // itself (no copy in user space); the leader and trailer bodies have slots of
  // their own. A 320x240 RGB8 frame in 8 KiB packets was 31 sendto calls per
  // frame (8 cameras at 25 fps: 6200 system calls a second); it is now one or
  // a few (UIO_MAXIOV caps a call at 1024 datagrams). The buffers are members
  // kept over frames: no allocation per frame or packet.
  const size_t payload_packets = image != nullptr ? (payload_ + block - 1) / block : 0;
  const size_t packets = payload_packets + 2;
  headers_.resize(packets * kGvspHeader);
  iov_.resize(2 * packets);
  msgs_.resize(packets);
  auto header = [&](size_t k, uint8_t format, uint32_t packet_id) {
    uint8_t* h = headers_.data() + k * kGvspHeader;
    Put16(h, 0x0000);  // status: success
    Put16(h + 2, block_id);
    Put32(h + 4, (uint32_t{format} << 24) | (packet_id & 0x00ffffff));
    iov_[2 * k] = {h, kGvspHeader};
  };
  // Image leader: flags, payload type, timestamp, pixel format, size, offset, padding.
  uint8_t* d = leader_;
  std::memset(d, 0, sizeof(leader_));
  Put16(d + 2, kGvspPayloadImage);
  Put32(d + 4, static_cast<uint32_t>(timestamp >> 32));
  Put32(d + 8, static_cast<uint32_t>(timestamp));
  Put32(d + 12, pixel_format);
  Put32(d + 16, static_cast<uint32_t>(w));
  Put32(d + 20, static_cast<uint32_t>(h));
  Put32(d + 24, static_cast<uint32_t>(x));
  Put32(d + 28, static_cast<uint32_t>(y));
  header(0, kGvspLeader, 0);
  iov_[1] = {leader_, sizeof(leader_)};
  for (size_t k = 0; k < payload_packets; ++k) {
    const size_t offset = k * block;
    header(k + 1, kGvspPayload, static_cast<uint32_t>(k + 1));
    iov_[2 * (k + 1) + 1] = {const_cast<uint8_t*>(image) + offset, std::min(block, payload_ - offset)};
  }
  // Trailer: payload type, size y.
  Put32(trailer_, kGvspPayloadImage);
  Put32(trailer_ + 4, static_cast<uint32_t>(h));
  header(packets - 1, kGvspTrailer, static_cast<uint32_t>(packets - 1));
  iov_[2 * (packets - 1) + 1] = {trailer_, sizeof(trailer_)};
  for (size_t k = 0; k < packets; ++k) {
    msghdr& m = msgs_[k].msg_hdr;
    m = msghdr{};
    m.msg_name = &to;
    m.msg_namelen = sizeof(to);
    m.msg_iov = &iov_[2 * k];
    m.msg_iovlen = 2;
    msgs_[k].msg_len = 0;
  }
  uint64_t errors = 0;
  for (size_t k = 0; k < packets;) {
    const int n = sendmmsg(gvsp_fd_, msgs_.data() + k, static_cast<unsigned>(std::min<size_t>(packets - k, 1024)), 0);
    if (n > 0) {
      k += static_cast<size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      ++errors;  // this datagram failed (as a failed sendto did): go on with the next
      ++k;
    }
  }
  std::lock_guard<std::mutex> lock(counters_mu_);
  ++counters_.frames_sent;
  counters_.send_errors += errors;
}

}  // namespace hullcast::sim
