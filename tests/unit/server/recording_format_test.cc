// Recording format (issue 6, acceptance 5): round trip over several chunks,
// recovery without index, with a stale index, after truncation and after
// random byte corruption (counted, never a crash).
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "server/recording_format.h"

namespace hullcast::server {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("hullcast_rec_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

std::string Payload(int i, std::mt19937& rng) {
  std::string s(100 + rng() % 3000, '\0');
  for (auto& c : s) c = static_cast<char>(rng());
  s[0] = static_cast<char>(i);
  return s;
}

struct Written {
  std::vector<std::string> payloads;
  std::vector<std::string> topics;
};

Written WriteRecording(const std::string& dir, int n, RecordWriterOptions o) {
  std::mt19937 rng(42);
  Written w;
  auto writer = RecordWriter::Create(dir, o);
  EXPECT_TRUE(writer.ok()) << writer.status().ToString();
  for (int i = 0; i < n; ++i) {
    w.payloads.push_back(Payload(i, rng));
    w.topics.push_back(i % 3 == 0 ? "health.cam" + std::to_string(i % 8) : "mesh");
    EXPECT_TRUE(writer->Append(w.topics.back(), i, 1'000'000'000LL + i * 40'000'000LL, w.payloads.back()).ok());
  }
  EXPECT_TRUE(writer->Close().ok());
  return w;
}

void ExpectPrefix(const RecordingReader& r, const Written& w, size_t n) {
  ASSERT_EQ(r.size(), n);
  for (size_t i = 0; i < n; ++i) {
    auto rec = r.Read(i);
    ASSERT_TRUE(rec.ok()) << rec.status().ToString();
    EXPECT_EQ(rec->payload, w.payloads[i]) << i;
    EXPECT_EQ(rec->topic, w.topics[i]);
    EXPECT_EQ(rec->frame_id, i);
    EXPECT_EQ(rec->wall_ns, 1'000'000'000LL + static_cast<int64_t>(i) * 40'000'000LL);
  }
}

TEST(RecordingFormat, RoundTripOverSeveralChunks) {
  const std::string dir = TempDir("roundtrip");
  const Written w = WriteRecording(dir, 200, {.chunk_bytes = 50'000, .index_every = 7});
  EXPECT_GT(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 4);
  auto r = RecordingReader::Open(dir);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->summary().index_found);
  EXPECT_EQ(r->summary().from_index, 200u);
  EXPECT_EQ(r->summary().recovered, 0u);
  ExpectPrefix(*r, w, 200);
  // A second writer into the same directory is refused.
  EXPECT_FALSE(RecordWriter::Create(dir).ok());
  fs::remove_all(dir);
}

TEST(RecordingFormat, MissingOrGarbageIndexIsRecoveredByScanning) {
  const std::string dir = TempDir("noindex");
  const Written w = WriteRecording(dir, 60, {.chunk_bytes = 30'000, .index_every = 1000});
  fs::remove(fs::path(dir) / kIndexFile);
  auto r = RecordingReader::Open(dir);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->summary().index_found);
  EXPECT_EQ(r->summary().recovered, 60u);
  ExpectPrefix(*r, w, 60);
  std::ofstream(fs::path(dir) / kIndexFile, std::ios::binary) << "\xff\xff\xff garbage";
  auto g = RecordingReader::Open(dir);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->summary().recovered, 60u);
  ExpectPrefix(*g, w, 60);
  fs::remove_all(dir);
}

TEST(RecordingFormat, TruncatedLastRecordLosesOnlyThatRecord) {
  const std::string dir = TempDir("trunc");
  const Written w = WriteRecording(dir, 30, {.chunk_bytes = 1u << 30, .index_every = 1000});
  const fs::path chunk = fs::path(dir) / ChunkFileName(0);
  fs::resize_file(chunk, fs::file_size(chunk) - 5);  // as if killed inside the last write
  auto r = RecordingReader::Open(dir);
  ASSERT_TRUE(r.ok());
  // The final index names 30 records; the last no longer verifies.
  EXPECT_EQ(r->summary().from_index, 29u);
  EXPECT_EQ(r->summary().index_rejected, 1u);
  EXPECT_EQ(r->summary().corrupt_chunks, 1u);
  EXPECT_GT(r->summary().discarded_bytes, 0u);
  ExpectPrefix(*r, w, 29);
  fs::remove_all(dir);
}

TEST(RecordingFormat, CorruptBytesAreCountedNeverCrash) {
  const std::string dir = TempDir("corrupt");
  const Written w = WriteRecording(dir, 40, {.chunk_bytes = 1u << 30, .index_every = 1000});
  const fs::path chunk = fs::path(dir) / ChunkFileName(0);
  std::string original;
  {
    std::ifstream in(chunk, std::ios::binary);
    original.assign(std::istreambuf_iterator<char>(in), {});
  }
  // One payload byte in the middle: the index still names the record, the
  // header verifies, Read() reports DataLoss for exactly that record.
  {
    auto r = RecordingReader::Open(dir);
    ASSERT_TRUE(r.ok());
    const auto e = r->entries()[20];
    std::string bad = original;
    bad[e.offset() + e.size() - 3] ^= 0x5a;
    std::ofstream(chunk, std::ios::binary | std::ios::trunc) << bad;
    auto r2 = RecordingReader::Open(dir);
    ASSERT_TRUE(r2.ok());
    EXPECT_EQ(r2->size(), 40u);
    int failures = 0;
    for (size_t i = 0; i < r2->size(); ++i) failures += !r2->Read(i).ok();
    EXPECT_EQ(failures, 1);
    // Without the index the scan stops at the bad record: 20 recovered.
    fs::remove(fs::path(dir) / kIndexFile);
    auto r3 = RecordingReader::Open(dir);
    ASSERT_TRUE(r3.ok());
    EXPECT_EQ(r3->summary().recovered, 20u);
    EXPECT_EQ(r3->summary().corrupt_chunks, 1u);
    ExpectPrefix(*r3, w, 20);
  }
  // Random corruption (seeded): whatever opens reads without crashing, and
  // every record that reads back is one that was written.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::string bad = original;
    const int flips = 1 + rng() % 8;
    for (int k = 0; k < flips; ++k) bad[rng() % bad.size()] = static_cast<char>(rng());
    if (trial % 4 == 0) bad.resize(rng() % bad.size());
    std::ofstream(chunk, std::ios::binary | std::ios::trunc) << bad;
    auto r = RecordingReader::Open(dir);
    ASSERT_TRUE(r.ok());
    for (size_t i = 0; i < r->size(); ++i) {
      auto rec = r->Read(i);
      if (!rec.ok()) continue;
      ASSERT_LT(rec->frame_id, 40u);
      EXPECT_EQ(rec->payload, w.payloads[rec->frame_id]);
    }
  }
  fs::remove_all(dir);
}

TEST(RecordingFormat, OptionsValidate) {
  EXPECT_TRUE(RecordWriterOptions{}.Validate().ok());
  EXPECT_FALSE((RecordWriterOptions{.chunk_bytes = 0}).Validate().ok());
  EXPECT_FALSE((RecordWriterOptions{.index_every = 0}).Validate().ok());
  EXPECT_FALSE(RecordingReader::Open("/nonexistent/hullcast").ok());
}

}  // namespace
}  // namespace hullcast::server
