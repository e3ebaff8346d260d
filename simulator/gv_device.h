// An event-driven GigE Vision device on one IPv4 address (issue 6: trigger
// latency), around Aravis' ArvFakeCamera register model.
//
// Why not ArvGvFakeCamera's own device thread (Aravis 0.8.26): it looks at its
// TriggerSoftware register only on a time grid (1 / trigger frequency, aligned
// to wall-clock multiples of the period), and it sleeps in g_poll() with a
// millisecond timeout truncated down, so the last sub-millisecond of every grid
// period is a busy loop of zero-timeout polls: at a 200 Hz grid that is ~20 %
// of a core per camera on an idle machine (8 cameras: more than the 2 cores of
// this machine), at the 25 Hz default up to 40 ms before an exposure starts.
// A real camera starts its exposure when the trigger arrives.
//
// This device speaks the same protocol on the wire — GVCP on UDP 3956
// (discovery, READREG/WRITEREG, READMEM/WRITEMEM, control channel privilege
// with heartbeat timeout; PACKETRESEND is ignored, as by the fake camera) and
// GVSP on stream channel 0 (image leader, payload blocks of GevSCPSPacketSize,
// trailer; standard 16-bit block ids) — and keeps every register, the GenICam
// XML and the image fill in the ArvFakeCamera (arv_fake_camera_read/
// write_memory, arv_fake_camera_fill_buffer with the fill-pattern callback), so
// a receiver (the capture daemon, arv-viewer, arv-camera-test) sees the same
// device as before. What changes is when things happen: its GVCP thread sleeps
// in ppoll() until a GVCP packet or a Wake() (the studio's Line0 emulation
// writes the trigger registers from outside) and acks at once; its stream
// thread sleeps until there is a frame to send (a TriggerSoftware write is
// answered with a frame at once, stamped with the command's kernel receive
// time, when the exposure starts) or the next free-run frame time. Filling a
// frame (the fill callback may wait for a render) never holds back an ack: a
// receiver's trigger write blocks until it. Free run keeps the fake camera's
// frame clock (AcquisitionFramePeriod on wall-clock multiples).
//
// Packet layouts: GigE Vision 2.0 §15–16 (GVCP header: key 0x42, flags,
// command, length, request id; acks: status, command, length, ack id) and
// §24–25 (GVSP header: status, block id, packet format << 24 | packet id).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <sys/socket.h>
#include <sys/uio.h>

#include "core/status.h"

typedef struct _ArvFakeCamera ArvFakeCamera;
typedef struct _ArvBuffer ArvBuffer;

namespace hullcast::sim {

struct GvDeviceCounters {
  uint64_t gvcp_packets = 0;    // commands received
  uint64_t frames_sent = 0;     // frames whose packets went out
  uint64_t frames_dropped = 0;  // frames not sent (SetDropping)
  uint64_t send_errors = 0;     // GVSP sendto failures
  uint64_t triggers_ignored = 0;  // TriggerSoftware while busy (one already waiting)
};

class GvDevice {
 public:
  // Binds GVCP (address:3956) and the GVSP source socket on `address`, and the
  // global discovery port (255.255.255.255:3956, shared with the other devices
  // of the process); starts the device threads (GVCP, stream). The ArvFakeCamera is created
  // with `serial` and the default GenICam XML; configure it (fake()) before
  // a receiver connects.
  static Result<std::unique_ptr<GvDevice>> Start(const std::string& address, const std::string& serial);
  ~GvDevice();  // joins the thread, closes the sockets
  GvDevice(const GvDevice&) = delete;
  GvDevice& operator=(const GvDevice&) = delete;

  ArvFakeCamera* fake() const { return fake_; }
  // Registers were written from outside the device thread (e.g. TriggerSoftware):
  // look at them now.
  void Wake();
  // While true, frames are filled (the callback runs) but none of their packets
  // is sent: the whole frame is lost on the wire (the simulator's drop fault).
  // Called from the fill callback, i.e. on the stream thread, for the frame
  // being filled.
  void SetDropping(bool dropping) { dropping_ = dropping; }
  // From the fill callback (stream thread): when the TriggerSoftware command
  // that the frame being filled answers was received (host wall clock, ns),
  // i.e. when its exposure started; 0 when the frame answers none (a trigger
  // register set from outside, free run).
  int64_t answering_trigger_wall_ns() const { return answering_trigger_ns_; }
  // When the TriggerSoftware command waiting behind the frame being filled was
  // received (0: none waits).
  int64_t waiting_trigger_wall_ns() {
    std::lock_guard<std::mutex> lock(stream_mu_);
    return queued_trigger_ns_.empty() ? 0 : queued_trigger_ns_.front();
  }
  GvDeviceCounters counters() const;

 private:
  GvDevice() = default;
  void Loop();        // GVCP: answers at once, queues triggers
  void StreamLoop();  // GVSP: fills and sends frames
  void Kick();
  void HandleGvcp(int fd);
  void Answer(int fd, const uint8_t* packet, size_t size, const void* from, unsigned from_len);
  void UpdateStream();
  void SendFrame();

  ArvFakeCamera* fake_ = nullptr;
  int gvcp_fd_ = -1, discovery_fd_ = -1, gvsp_fd_ = -1, wake_fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_, stream_thread_;
  std::mutex stream_mu_;  // guards queued_trigger_ns_, kicked_
  std::condition_variable stream_cv_;
  bool kicked_ = false;

  // Stream thread only (streaming state), GVCP thread only (controller state).
  bool streaming_ = false;
  ArvBuffer* buffer_ = nullptr;
  size_t payload_ = 0;
  int64_t next_free_run_us_ = 0;  // wall clock µs of the next free-run frame (0 = none)
  bool has_controller_ = false;
  uint32_t controller_ip_ = 0;  // network order
  uint16_t controller_port_ = 0;
  int64_t controller_time_us_ = 0;
  bool dropping_ = false;
  std::deque<int64_t> queued_trigger_ns_;  // TriggerSoftware commands not yet answered (wall ns received)
  int64_t answering_trigger_ns_ = 0;       // the one the frame being filled answers (0: none)
  int64_t received_ns_ = 0;                // kernel receive stamp of the GVCP packet being answered
  bool has_last_trigger_id_ = false;
  uint16_t last_trigger_id_ = 0;  // GVCP request id of the last one (retries repeat it)

  // SendFrame's datagrams (stream thread only; kept over frames).
  std::vector<uint8_t> headers_;
  std::vector<iovec> iov_;
  std::vector<mmsghdr> msgs_;
  uint8_t leader_[36] = {};
  uint8_t trailer_[8] = {};

  mutable std::mutex counters_mu_;
  GvDeviceCounters counters_;
};

}  // namespace hullcast::sim
