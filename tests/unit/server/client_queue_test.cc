#include "server/client_queue.h"

#include <gtest/gtest.h>

namespace hullcast::server {
namespace {

OutgoingMessage Msg(uint64_t id) { return {std::make_shared<const std::string>(std::to_string(id)), true, id, 0}; }

TEST(BoundedClientQueue, DropsOldestAndCounts) {
  BoundedClientQueue q(3);
  for (uint64_t i = 1; i <= 10; ++i) q.Push(Msg(i));
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(q.pushed(), 10u);
  EXPECT_EQ(q.max_depth(), 3u);
  // The newest three remain, oldest first.
  EXPECT_EQ(q.Pop().frame_id, 8u);
  EXPECT_EQ(q.Pop().frame_id, 9u);
  EXPECT_EQ(q.Pop().frame_id, 10u);
  EXPECT_TRUE(q.empty());
}

TEST(BoundedClientQueue, ReaderKeepingUpDropsNothing) {
  BoundedClientQueue q(2);
  for (uint64_t i = 0; i < 100; ++i) {
    EXPECT_FALSE(q.Push(Msg(i)));
    EXPECT_EQ(q.Pop().frame_id, i);
  }
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(BoundedClientQueue, PushReportsDrop) {
  BoundedClientQueue q(1);
  EXPECT_FALSE(q.Push(Msg(1)));
  EXPECT_TRUE(q.Push(Msg(2)));
  EXPECT_EQ(q.front().frame_id, 2u);
}

TEST(BoundedClientQueue, ZeroCapacityIsClampedToOne) {
  BoundedClientQueue q(0);
  EXPECT_EQ(q.capacity(), 1u);
  q.Push(Msg(1));
  q.Push(Msg(2));
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(q.dropped(), 1u);
}

TEST(BoundedClientQueue, SharedBytesAreNotCopied) {
  auto bytes = std::make_shared<const std::string>(std::string(1 << 20, 'x'));
  BoundedClientQueue a(4), b(4);
  a.Push({bytes, true, 1, 0});
  b.Push({bytes, true, 1, 0});
  EXPECT_EQ(a.front().bytes.get(), b.front().bytes.get());
  EXPECT_EQ(bytes.use_count(), 3);
}

}  // namespace
}  // namespace hullcast::server
