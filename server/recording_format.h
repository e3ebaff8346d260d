// On-disk recording format (issue 6, docs/recording.md): a directory of
// append-only chunk files plus an index. Every record carries its own CRC-32,
// so a recording whose writer was killed (kill -9, power loss) is recovered by
// scanning the chunks and stopping at the first record that is truncated or
// fails its checksum: a crash loses at most the record being written.
//
// Record layout, little-endian, in chunk-NNNNNN.bin:
//   [u32 magic 'HCR1'][u32 payload length][u32 crc32][u64 frame_id]
//   [i64 wall_ns][u16 topic length][topic bytes][payload bytes]
// crc32 (zlib polynomial) covers everything after the crc field (frame_id ..
// payload). The payload is the ZeroMQ payload frame byte-for-byte.
//
// index.pb is a RecordingIndex (proto/hullcast.proto) rewritten atomically
// (write index.pb.tmp, rename) every `index_every` records and at Close()
// (fsynced before the rename at Close only: see WriteIndex). It is an accelerator only: the reader trusts it as far as the
// records it names verify, then scans the chunks past its end.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "proto/hullcast.pb.h"

namespace hullcast::server {

inline constexpr uint32_t kRecordMagic = 0x31524348;  // "HCR1" little-endian
inline constexpr size_t kRecordHeaderBytes = 4 + 4 + 4 + 8 + 8 + 2;
inline constexpr const char* kIndexFile = "index.pb";

uint32_t Crc32(std::string_view bytes, uint32_t crc = 0);
std::string ChunkFileName(uint32_t chunk);  // "chunk-000007.bin"

struct RecordWriterOptions {
  // A new chunk starts once the current one holds at least this many bytes
  // (keeps files a manageable size; a record never spans chunks). > 0.
  uint64_t chunk_bytes = uint64_t{256} << 20;
  // The index is rewritten every this many records (> 0). Smaller = a
  // fresher index after a crash, at the cost of rewriting it more often.
  uint32_t index_every = 50;
  Status Validate() const;
};

// Appends records to a recording directory (created when missing; an
// existing recording there is refused). Writes go straight to the kernel with
// write(2), so a killed process loses nothing that Append returned for.
class RecordWriter {
 public:
  static Result<RecordWriter> Create(const std::string& dir, RecordWriterOptions options = {});
  RecordWriter(RecordWriter&&) noexcept;
  RecordWriter& operator=(RecordWriter&&) noexcept;
  ~RecordWriter();  // Close(), errors logged

  Status Append(std::string_view topic, uint64_t frame_id, int64_t wall_ns, std::string_view payload);
  // Writes the final index and closes the chunk. Idempotent.
  Status Close();

  uint64_t records() const { return index_.entries_size(); }
  uint64_t bytes() const { return bytes_; }
  const std::string& dir() const { return dir_; }

 private:
  RecordWriter() = default;
  Status OpenChunk();
  // durable: fsync before the rename (Create and Close; not on the hot path).
  Status WriteIndex(bool durable);

  std::string dir_;
  RecordWriterOptions options_;
  int fd_ = -1;
  uint32_t chunk_ = 0;
  uint64_t chunk_offset_ = 0;
  uint64_t bytes_ = 0;
  v1::RecordingIndex index_;
  std::string buffer_;
};

struct Record {
  std::string topic;
  uint64_t frame_id = 0;
  int64_t wall_ns = 0;
  std::string payload;
};

struct RecordingSummary {
  bool index_found = false;      // index.pb present and parsed
  uint64_t from_index = 0;       // records named by the index that verified
  uint64_t index_rejected = 0;   // index entries that did not verify (dropped)
  uint64_t recovered = 0;        // records found by scanning past the index
  uint64_t corrupt_chunks = 0;   // chunks whose scan stopped at a bad/truncated record
  uint64_t discarded_bytes = 0;  // bytes after the last valid record of such chunks
  std::vector<std::string> warnings;
};

// A recording opened for reading: the list of valid records in recording
// order. Never aborts on corrupt input; what cannot be verified is left out
// and counted in summary().
class RecordingReader {
 public:
  static Result<RecordingReader> Open(const std::string& dir);

  const std::vector<v1::RecordingIndexEntry>& entries() const { return entries_; }
  size_t size() const { return entries_.size(); }
  const RecordingSummary& summary() const { return summary_; }
  // Reads and re-verifies record i (DataLoss if the file changed since Open).
  Result<Record> Read(size_t i) const;

 private:
  std::string dir_;
  std::vector<v1::RecordingIndexEntry> entries_;
  RecordingSummary summary_;
};

}  // namespace hullcast::server
