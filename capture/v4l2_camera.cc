#include "capture/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/clock.h"

namespace hullcast::capture {
namespace {

int Xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

}  // namespace

int64_t TimevalToNanos(const timeval& tv) {
  return static_cast<int64_t>(tv.tv_sec) * 1000000000LL + static_cast<int64_t>(tv.tv_usec) * 1000LL;
}

int64_t MonotonicToWall(int64_t monotonic_ns, int64_t mono_now_ns, int64_t wall_now_ns) {
  return wall_now_ns - (mono_now_ns - monotonic_ns);
}

uint64_t SequenceGapCounter::Next(uint32_t sequence) {
  uint64_t missing = 0;
  if (last_.has_value()) {
    const uint32_t d = sequence - *last_;  // wraps modulo 2^32
    // A sequence that went backwards (driver restart) is a new start, not 4e9 drops.
    if (d >= 1 && d < (1u << 31)) missing = d - 1;
  }
  last_ = sequence;
  gaps_ += missing;
  return missing;
}

std::string FourccName(uint32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((f >> (8 * i)) & 0xff));
  if (s == "MJPG") return "MJPEG";
  return s;
}

std::optional<uint32_t> ChooseFormat(const std::vector<uint32_t>& offered, const std::string& requested) {
  auto has = [&](uint32_t f) { return std::find(offered.begin(), offered.end(), f) != offered.end(); };
  for (uint32_t f : offered) if (FourccName(f) == requested) return f;
  if (has(V4L2_PIX_FMT_YUYV)) return V4L2_PIX_FMT_YUYV;
  if (has(V4L2_PIX_FMT_MJPEG)) return V4L2_PIX_FMT_MJPEG;
  return std::nullopt;
}

V4l2Camera::V4l2Camera(std::string device) : device_(std::move(device)) {}
V4l2Camera::~V4l2Camera() { Close(); }

Status V4l2Camera::Fail(Status s) {
  std::lock_guard<std::mutex> lock(mu_);
  last_error_ = s.ToString();
  return s;
}

std::string V4l2Camera::last_error() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_error_;
}

CameraStats V4l2Camera::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  CameraStats s = stats_;
  s.sequence_gaps = gaps_.gaps();
  return s;
}

Status V4l2Camera::Open() {
  Close();
  fd_ = ::open(device_.c_str(), O_RDWR | O_NONBLOCK);
  if (fd_ < 0) return Fail(UnavailableError(Errno(device_)));
  v4l2_capability cap{};
  if (Xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) {
    Status s = UnavailableError(Errno(device_ + ": VIDIOC_QUERYCAP"));
    Close();
    return Fail(s);
  }
  const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
    Close();
    return Fail(InvalidArgumentError(device_ + ": not a streaming video capture device"));
  }
  return Status::Ok();
}

Status V4l2Camera::Configure(const CameraSettings& settings) {
  HC_RETURN_IF_ERROR(settings.Validate());
  if (fd_ < 0) return Fail(FailedPreconditionError(device_ + ": not open"));
  Unmap();
  std::vector<uint32_t> offered;
  for (uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(fd_, VIDIOC_ENUM_FMT, &d) < 0) break;
    offered.push_back(d.pixelformat);
  }
  auto chosen = ChooseFormat(offered, settings.pixel_format);
  if (!chosen) return Fail(InvalidArgumentError(device_ + ": offers neither YUYV nor MJPEG"));
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(fd_, VIDIOC_G_FMT, &fmt) < 0) return Fail(UnavailableError(Errno(device_ + ": VIDIOC_G_FMT")));
  fmt.fmt.pix.pixelformat = *chosen;
  if (settings.width > 0) {
    fmt.fmt.pix.width = static_cast<uint32_t>(settings.width);
    fmt.fmt.pix.height = static_cast<uint32_t>(settings.height);
  }
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (Xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) return Fail(UnavailableError(Errno(device_ + ": VIDIOC_S_FMT")));
  fourcc_ = fmt.fmt.pix.pixelformat;
  width_ = static_cast<int>(fmt.fmt.pix.width);
  height_ = static_cast<int>(fmt.fmt.pix.height);
  stride_ = fmt.fmt.pix.bytesperline;
  if (width_ <= 0 || height_ <= 0) return Fail(InvalidArgumentError(device_ + ": zero-size format"));
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe.numerator = 1000;
  parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(settings.frame_rate * 1000);
  (void)Xioctl(fd_, VIDIOC_S_PARM, &parm);  // not every driver allows it
  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(settings.buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(fd_, VIDIOC_REQBUFS, &req) < 0 || req.count < 2) {
    return Fail(UnavailableError(Errno(device_ + ": VIDIOC_REQBUFS")));
  }
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (Xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) return Fail(UnavailableError(Errno(device_ + ": VIDIOC_QUERYBUF")));
    void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (p == MAP_FAILED) return Fail(UnavailableError(Errno(device_ + ": mmap")));
    buffers_.push_back({p, b.length});
  }
  return Status::Ok();
}

Status V4l2Camera::Start() {
  if (fd_ < 0 || buffers_.empty()) return Fail(FailedPreconditionError(device_ + ": not configured"));
  for (uint32_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (Xioctl(fd_, VIDIOC_QBUF, &b) < 0) return Fail(UnavailableError(Errno(device_ + ": VIDIOC_QBUF")));
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(fd_, VIDIOC_STREAMON, &type) < 0) return Fail(UnavailableError(Errno(device_ + ": VIDIOC_STREAMON")));
  streaming_ = true;
  gaps_.Reset();
  return Status::Ok();
}

Status V4l2Camera::Stop() {
  if (fd_ < 0 || !streaming_) return Status::Ok();
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  streaming_ = false;
  if (Xioctl(fd_, VIDIOC_STREAMOFF, &type) < 0) return Fail(UnavailableError(Errno(device_ + ": VIDIOC_STREAMOFF")));
  return Status::Ok();
}

void V4l2Camera::Unmap() {
  for (auto& m : buffers_) munmap(m.data, m.length);
  buffers_.clear();
}

void V4l2Camera::Close() {
  if (fd_ < 0) return;
  (void)Stop();
  Unmap();
  ::close(fd_);
  fd_ = -1;
}

Result<CameraFrame> V4l2Camera::Grab(const Deadline& deadline) {
  if (fd_ < 0 || !streaming_) return FailedPreconditionError(device_ + ": not streaming");
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(deadline.Remaining()).count());
  const int r = poll(&p, 1, std::max(ms, 0));
  if (r == 0) {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.timeouts;
    return DeadlineExceededError(device_ + ": no frame before the deadline");
  }
  if (r < 0 || (p.revents & (POLLERR | POLLHUP | POLLNVAL))) {
    return Fail(UnavailableError(device_ + ": device gone (unplugged?)"));
  }
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
    if (errno == EAGAIN) return DeadlineExceededError(device_ + ": spurious wakeup");
    return Fail(UnavailableError(Errno(device_ + ": VIDIOC_DQBUF")));
  }
  CameraFrame f;
  const int64_t mono = MonotonicNanos(), wall = WallNanos();
  f.pixel_format = FourccName(fourcc_);
  f.width = width_;
  f.height = height_;
  f.stride = fourcc_ == V4L2_PIX_FMT_MJPEG ? 0 : stride_;
  f.device_frame_id = b.sequence;
  // UVC drivers stamp buffers on CLOCK_MONOTONIC (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC).
  const bool monotonic = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  f.camera_timestamp_ns = monotonic ? TimevalToNanos(b.timestamp) : mono;
  f.host_monotonic_ns = f.camera_timestamp_ns;
  f.host_wall_ns = MonotonicToWall(f.camera_timestamp_ns, mono, wall);
  f.complete = (b.flags & V4L2_BUF_FLAG_ERROR) == 0 && b.index < buffers_.size();
  if (b.index < buffers_.size()) {
    const auto* d = static_cast<const uint8_t*>(buffers_[b.index].data);
    f.data.assign(d, d + std::min<size_t>(b.bytesused, buffers_[b.index].length));
  }
  (void)Xioctl(fd_, VIDIOC_QBUF, &b);
  std::lock_guard<std::mutex> lock(mu_);
  gaps_.Next(b.sequence);
  ++(f.complete ? stats_.completed : stats_.failures);
  return f;
}

std::vector<CameraInfo> ListV4l2Cameras() {
  std::vector<CameraInfo> out;
  std::error_code ec;
  std::vector<std::string> nodes;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("video", 0) == 0) nodes.push_back(e.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  for (const auto& node : nodes) {
    const int fd = ::open(node.c_str(), O_RDWR | O_NONBLOCK);
    if (fd < 0) continue;
    v4l2_capability cap{};
    if (Xioctl(fd, VIDIOC_QUERYCAP, &cap) == 0) {
      const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
      if (caps & V4L2_CAP_VIDEO_CAPTURE) {
        CameraInfo c;
        c.backend = "v4l2";
        c.id = node;
        c.address = node;
        c.model = reinterpret_cast<const char*>(cap.card);
        c.serial = reinterpret_cast<const char*>(cap.bus_info);
        c.protocol = reinterpret_cast<const char*>(cap.driver);
        out.push_back(std::move(c));
      }
    }
    ::close(fd);
  }
  return out;
}

}  // namespace hullcast::capture
