#include "simulator/gv_trigger_record.h"

#include <cstdio>
#include <fstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast::sim {
namespace {

TriggerEntry Entry(int camera, int64_t index, uint64_t frame_id) {
  TriggerEntry e;
  e.camera = camera;
  e.trigger_index = index;
  e.scene_frame = index + 10;
  e.frame_id = frame_id;
  return e;
}

TEST(TriggerRecord, KeepsEntriesPerCameraAndFindsByFrameId) {
  TriggerRecord r(2, 4);
  for (int i = 0; i < 6; ++i) r.Add(Entry(1, i, 65533 + i > 65535 ? i - 2 : 65533 + i));
  r.Add(Entry(0, 0, 7));
  r.Add(Entry(5, 0, 7));  // no such camera: ignored
  EXPECT_EQ(r.Count(1), 6u);
  EXPECT_EQ(r.Entries(1).size(), 4u);  // capacity
  EXPECT_EQ(r.Entries(1).front().trigger_index, 2);
  auto hit = r.FindByFrameId(1, 1);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->trigger_index, 3);
  EXPECT_FALSE(r.FindByFrameId(1, 65533).has_value());  // evicted
  EXPECT_EQ(r.Count(0), 1u);
  EXPECT_EQ(r.Count(5), 0u);
}

TEST(TriggerRecord, WaitForCountWakesOnAdd) {
  TriggerRecord r(1);
  std::thread t([&] {
    for (int i = 0; i < 3; ++i) r.Add(Entry(0, i, i + 1));
  });
  EXPECT_TRUE(r.WaitForCount(0, 3, std::chrono::seconds(10)));
  t.join();
  EXPECT_FALSE(r.WaitForCount(0, 4, std::chrono::milliseconds(20)));
}

TEST(TriggerRecord, WritesJsonLines) {
  const std::string path = ::testing::TempDir() + "/trigger_record_test.jsonl";
  TriggerRecord r(1);
  ASSERT_TRUE(r.OpenLog(path).ok());
  TriggerEntry e = Entry(0, 4, 65401);
  e.source = TriggerSource::kLine0;
  e.dropped = true;
  e.scene_time_s = 0.56;
  r.Add(e);
  r.Add(Entry(0, 5, 65402));
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_THAT(line, ::testing::HasSubstr("\"trigger_index\":4,\"source\":\"line0\",\"scene_frame\":14"));
  EXPECT_THAT(line, ::testing::HasSubstr("\"frame_id\":65401"));
  EXPECT_THAT(line, ::testing::HasSubstr("\"dropped\":true"));
  EXPECT_THAT(line, ::testing::HasSubstr("\"scene_time_s\":0.56"));
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_FALSE(std::getline(in, line));
  EXPECT_FALSE(r.OpenLog("/nonexistent-dir/x.jsonl").ok());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace hullcast::sim
