#include "server/recording_format.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/clock.h"
#include "core/log.h"
#include "proto/messages.h"

namespace hullcast::server {
namespace fs = std::filesystem;

namespace {

void PutU16(std::string& b, uint16_t v) { b.append(reinterpret_cast<const char*>(&v), 2); }
void PutU32(std::string& b, uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); }
void PutU64(std::string& b, uint64_t v) { b.append(reinterpret_cast<const char*>(&v), 8); }
template <typename T>
T Get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

Status WriteAll(int fd, std::string_view bytes, const std::string& what) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return IoError(what + ": " + std::strerror(errno));
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return Status::Ok();
}

struct Header {
  uint32_t length = 0;
  uint32_t crc = 0;
  uint64_t frame_id = 0;
  int64_t wall_ns = 0;
  uint16_t topic_len = 0;
  uint64_t size() const { return kRecordHeaderBytes + topic_len + uint64_t{length}; }
};

// Reads the header at `offset`; false when it is truncated or the magic is wrong.
bool ReadHeader(std::ifstream& in, uint64_t offset, uint64_t file_size, Header* h) {
  if (offset + kRecordHeaderBytes > file_size) return false;
  char buf[kRecordHeaderBytes];
  in.clear();
  in.seekg(static_cast<std::streamoff>(offset));
  if (!in.read(buf, sizeof(buf))) return false;
  if (Get<uint32_t>(buf) != kRecordMagic) return false;
  h->length = Get<uint32_t>(buf + 4);
  h->crc = Get<uint32_t>(buf + 8);
  h->frame_id = Get<uint64_t>(buf + 12);
  h->wall_ns = Get<int64_t>(buf + 20);
  h->topic_len = Get<uint16_t>(buf + 28);
  return offset + h->size() <= file_size;
}

// Reads the whole record at `offset` and checks its CRC.
Result<Record> ReadRecord(std::ifstream& in, uint64_t offset, uint64_t file_size) {
  Header h;
  if (!ReadHeader(in, offset, file_size, &h)) return DataLossError("bad or truncated record header at " + std::to_string(offset));
  std::string body(h.size() - 12, '\0');  // from frame_id to the end
  in.clear();
  in.seekg(static_cast<std::streamoff>(offset + 12));
  if (!in.read(body.data(), static_cast<std::streamsize>(body.size())))
    return DataLossError("truncated record at " + std::to_string(offset));
  if (Crc32(body) != h.crc) return DataLossError("checksum mismatch in record at " + std::to_string(offset));
  Record r;
  r.frame_id = h.frame_id;
  r.wall_ns = h.wall_ns;
  r.topic = body.substr(18, h.topic_len);
  r.payload = body.substr(18 + h.topic_len);
  return r;
}

uint64_t FileSize(const fs::path& p) {
  std::error_code ec;
  const auto s = fs::file_size(p, ec);
  return ec ? 0 : s;
}

}  // namespace

uint32_t Crc32(std::string_view bytes, uint32_t crc) {
  // zlib's crc32 takes a uInt length; feed large buffers in pieces.
  uLong c = crc;
  while (!bytes.empty()) {
    const size_t n = std::min<size_t>(bytes.size(), 1u << 30);
    c = ::crc32(c, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(n));
    bytes.remove_prefix(n);
  }
  return static_cast<uint32_t>(c);
}

std::string ChunkFileName(uint32_t chunk) {
  char name[32];
  std::snprintf(name, sizeof(name), "chunk-%06u.bin", chunk);
  return name;
}

Status RecordWriterOptions::Validate() const {
  if (chunk_bytes == 0) return InvalidArgumentError("chunk_bytes must be > 0");
  if (index_every == 0) return InvalidArgumentError("index_every must be > 0");
  return Status::Ok();
}

Result<RecordWriter> RecordWriter::Create(const std::string& dir, RecordWriterOptions options) {
  HC_RETURN_IF_ERROR(options.Validate());
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return IoError("cannot create recording directory " + dir + ": " + ec.message());
  if (fs::exists(fs::path(dir) / kIndexFile) || fs::exists(fs::path(dir) / ChunkFileName(0)))
    return FailedPreconditionError("a recording already exists in " + dir);
  RecordWriter w;
  w.dir_ = dir;
  w.options_ = options;
  w.index_.set_schema_version(proto::kSchemaVersion);
  w.index_.set_created_wall_ns(WallNanos());
  w.index_.set_created_by("hullcast record");
  HC_RETURN_IF_ERROR(w.OpenChunk());
  HC_RETURN_IF_ERROR(w.WriteIndex(/*durable=*/true));
  return w;
}

RecordWriter::RecordWriter(RecordWriter&& o) noexcept { *this = std::move(o); }
RecordWriter& RecordWriter::operator=(RecordWriter&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) (void)Close();
    dir_ = std::move(o.dir_);
    options_ = o.options_;
    fd_ = std::exchange(o.fd_, -1);
    chunk_ = o.chunk_;
    chunk_offset_ = o.chunk_offset_;
    bytes_ = o.bytes_;
    index_ = std::move(o.index_);
  }
  return *this;
}
RecordWriter::~RecordWriter() {
  if (fd_ >= 0) {
    Status s = Close();
    if (!s.ok()) Log("server")->error("recording {}: close failed: {}", dir_, s.ToString());
  }
}

Status RecordWriter::OpenChunk() {
  const std::string path = (fs::path(dir_) / ChunkFileName(chunk_)).string();
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) return IoError("cannot create " + path + ": " + std::strerror(errno));
  chunk_offset_ = 0;
  return Status::Ok();
}

Status RecordWriter::WriteIndex(bool durable) {
  const fs::path tmp = fs::path(dir_) / (std::string(kIndexFile) + ".tmp");
  std::string bytes;
  if (!index_.SerializeToString(&bytes)) return InternalError("cannot serialize the recording index");
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return IoError("cannot create " + tmp.string() + ": " + std::strerror(errno));
  Status s = WriteAll(fd, bytes, tmp.string());
  // The final index is fsynced before the rename (otherwise a power loss can
  // leave a renamed but empty index). The periodic ones are not: an fsync can
  // take tens of milliseconds on a busy disk, during which frames would queue
  // in ZeroMQ, where a kill -9 loses them; the page cache survives a killed
  // process, and after a power loss a bad index only makes the reader scan.
  if (s.ok() && durable && ::fsync(fd) != 0) s = IoError("fsync " + tmp.string() + ": " + std::strerror(errno));
  ::close(fd);
  HC_RETURN_IF_ERROR(s);
  std::error_code ec;
  fs::rename(tmp, fs::path(dir_) / kIndexFile, ec);
  if (ec) return IoError("cannot rename " + tmp.string() + ": " + ec.message());
  return Status::Ok();
}

Status RecordWriter::Append(std::string_view topic, uint64_t frame_id, int64_t wall_ns, std::string_view payload) {
  if (fd_ < 0) return FailedPreconditionError("recording " + dir_ + " is closed");
  if (topic.size() > 0xFFFF) return InvalidArgumentError("topic longer than 65535 bytes");
  if (payload.size() > 0xFFFFFFFFull) return InvalidArgumentError("payload larger than 4 GiB");
  if (chunk_offset_ > 0 && chunk_offset_ >= options_.chunk_bytes) {
    ::close(fd_);
    fd_ = -1;
    ++chunk_;
    HC_RETURN_IF_ERROR(OpenChunk());
  }
  // One write(2) per record (header and payload in one buffer) so a kill
  // leaves at most one partial record at the end of the chunk.
  std::string& b = buffer_;
  b.clear();
  PutU32(b, kRecordMagic);
  PutU32(b, static_cast<uint32_t>(payload.size()));
  PutU32(b, 0);  // crc, filled below
  PutU64(b, frame_id);
  PutU64(b, static_cast<uint64_t>(wall_ns));
  PutU16(b, static_cast<uint16_t>(topic.size()));
  b.append(topic);
  b.append(payload);
  const uint32_t crc = Crc32(std::string_view(b).substr(12));
  std::memcpy(b.data() + 8, &crc, 4);
  HC_RETURN_IF_ERROR(WriteAll(fd_, b, dir_ + "/" + ChunkFileName(chunk_)));

  auto* e = index_.add_entries();
  e->set_topic(std::string(topic));
  e->set_frame_id(frame_id);
  e->set_chunk_file(ChunkFileName(chunk_));
  e->set_offset(chunk_offset_);
  e->set_size(b.size());
  e->set_crc32(crc);
  e->set_wall_ns(wall_ns);
  chunk_offset_ += b.size();
  bytes_ += b.size();
  if (index_.entries_size() % options_.index_every == 0) HC_RETURN_IF_ERROR(WriteIndex(/*durable=*/false));
  return Status::Ok();
}

Status RecordWriter::Close() {
  if (fd_ < 0) return Status::Ok();
  Status s = Status::Ok();
  if (::fsync(fd_) != 0) s = IoError("fsync: " + std::string(std::strerror(errno)));
  ::close(fd_);
  fd_ = -1;
  Status i = WriteIndex(/*durable=*/true);
  return s.ok() ? i : s;
}

// --- Reader ------------------------------------------------------------------

Result<RecordingReader> RecordingReader::Open(const std::string& dir) {
  if (!fs::is_directory(dir)) return NotFoundError("no recording directory " + dir);
  RecordingReader r;
  r.dir_ = dir;
  std::vector<uint32_t> chunks;
  for (const auto& e : fs::directory_iterator(dir)) {
    unsigned n = 0;
    char tail = 0;
    const std::string name = e.path().filename().string();
    if (std::sscanf(name.c_str(), "chunk-%6u.bi%c", &n, &tail) == 2 && tail == 'n' && name == ChunkFileName(n))
      chunks.push_back(n);
  }
  std::sort(chunks.begin(), chunks.end());
  if (chunks.empty()) return NotFoundError("no chunk files in " + dir);

  // 1. Index entries, in order, as far as they verify. Only headers are
  //    checked here (magic, lengths, crc field equal to the index's); the
  //    payload CRC is checked by Read(), and fully for the last entry since a
  //    crash can only damage the end.
  uint32_t scan_chunk = chunks.front();
  uint64_t scan_offset = 0;
  {
    std::ifstream idx(fs::path(dir) / kIndexFile, std::ios::binary);
    v1::RecordingIndex index;
    if (idx) {
      std::string bytes((std::istreambuf_iterator<char>(idx)), std::istreambuf_iterator<char>());
      if (index.ParseFromString(bytes)) {
        r.summary_.index_found = true;
      } else {
        r.summary_.warnings.push_back("index.pb does not parse; scanning the chunks");
      }
    }
    std::string open_name;
    std::ifstream in;
    uint64_t size = 0;
    for (int i = 0; i < index.entries_size(); ++i) {
      const auto& e = index.entries(i);
      bool ok = std::find_if(chunks.begin(), chunks.end(), [&](uint32_t c) { return ChunkFileName(c) == e.chunk_file(); }) !=
                chunks.end();
      if (ok && e.chunk_file() != open_name) {
        in = std::ifstream(fs::path(dir) / e.chunk_file(), std::ios::binary);
        open_name = e.chunk_file();
        size = FileSize(fs::path(dir) / e.chunk_file());
      }
      Header h;
      ok = ok && ReadHeader(in, e.offset(), size, &h) && h.size() == e.size() && h.crc == e.crc32() &&
           h.frame_id == e.frame_id();
      if (ok && i + 1 == index.entries_size()) ok = ReadRecord(in, e.offset(), size).ok();
      if (!ok) {
        r.summary_.index_rejected = index.entries_size() - i;
        r.summary_.warnings.push_back("index entry " + std::to_string(i) + " does not match its chunk; scanning from there");
        break;
      }
      r.entries_.push_back(e);
      unsigned n = 0;
      std::sscanf(e.chunk_file().c_str(), "chunk-%6u", &n);
      scan_chunk = n;
      scan_offset = e.offset() + e.size();
    }
    r.summary_.from_index = r.entries_.size();
  }

  // 2. Scan the chunks past the index: each record fully verified, each chunk
  //    up to its first bad or truncated record.
  for (uint32_t c : chunks) {
    if (c < scan_chunk) continue;
    const fs::path path = fs::path(dir) / ChunkFileName(c);
    const uint64_t size = FileSize(path);
    std::ifstream in(path, std::ios::binary);
    uint64_t offset = c == scan_chunk ? scan_offset : 0;
    while (offset < size) {
      Result<Record> rec = ReadRecord(in, offset, size);
      if (!rec.ok()) {
        ++r.summary_.corrupt_chunks;
        r.summary_.discarded_bytes += size - offset;
        r.summary_.warnings.push_back(ChunkFileName(c) + ": " + rec.status().message() + "; " +
                                      std::to_string(size - offset) + " bytes discarded");
        break;
      }
      v1::RecordingIndexEntry e;
      e.set_topic(rec->topic);
      e.set_frame_id(rec->frame_id);
      e.set_chunk_file(ChunkFileName(c));
      e.set_offset(offset);
      e.set_size(kRecordHeaderBytes + rec->topic.size() + rec->payload.size());
      Header h;
      ReadHeader(in, offset, size, &h);
      e.set_crc32(h.crc);
      e.set_wall_ns(rec->wall_ns);
      offset += e.size();
      r.entries_.push_back(std::move(e));
      ++r.summary_.recovered;
    }
  }
  for (const auto& w : r.summary_.warnings) Log("server")->warn("recording {}: {}", dir, w);
  return r;
}

Result<Record> RecordingReader::Read(size_t i) const {
  if (i >= entries_.size()) return InvalidArgumentError("record " + std::to_string(i) + " out of range");
  const auto& e = entries_[i];
  const fs::path path = fs::path(dir_) / e.chunk_file();
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError("cannot open " + path.string());
  Result<Record> r = ReadRecord(in, e.offset(), FileSize(path));
  if (!r.ok()) return r.status().WithContext(path.string());
  return r;
}

}  // namespace hullcast::server
