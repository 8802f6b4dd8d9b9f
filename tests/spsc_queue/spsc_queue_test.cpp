#include "interfaces/spsc_queue.hpp"

#include <gtest/gtest.h>

using strapdown::OverflowPolicy;
using strapdown::SpscQueue;

TEST(SpscQueue, DeliversMessagesInOrder) {
  SpscQueue<int, 3> q;
  EXPECT_TRUE(q.push(1));
  EXPECT_TRUE(q.push(2));
  int v = 0;
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 1);
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 2);
  EXPECT_FALSE(q.pop(v));
}

TEST(SpscQueue, PushFailsWhenFullAndCountsTheOverflow) {
  SpscQueue<int, 2> q;
  EXPECT_TRUE(q.push(1));
  EXPECT_TRUE(q.push(2));
  EXPECT_FALSE(q.push(3));
  EXPECT_FALSE(q.push(4));
  EXPECT_EQ(q.overflow_count(), 2u);
  int v = 0;
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 1);  // drop-newest: the old messages survive
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 2);
}

TEST(SpscQueue, ReplaceLatestOverwritesTheNewestAndStillCounts) {
  SpscQueue<int, 2, OverflowPolicy::kReplaceLatest> q;
  q.push(1);
  q.push(2);
  EXPECT_FALSE(q.push(3));
  EXPECT_EQ(q.overflow_count(), 1u);
  int v = 0;
  q.pop(v);
  EXPECT_EQ(v, 1);
  q.pop(v);
  EXPECT_EQ(v, 3);
}

TEST(SpscQueue, PopLatestDrainsAndKeepsTheNewest) {
  SpscQueue<int, 4> q;
  q.push(1);
  q.push(2);
  q.push(3);
  int v = 0;
  ASSERT_TRUE(q.pop_latest(v));
  EXPECT_EQ(v, 3);
  EXPECT_TRUE(q.empty());
  EXPECT_FALSE(q.pop_latest(v));
}

TEST(SpscQueue, WrapsAroundItsStorageIndefinitely) {
  SpscQueue<int, 3> q;
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(q.push(i));
    int v = -1;
    ASSERT_TRUE(q.pop(v));
    ASSERT_EQ(v, i);
  }
  EXPECT_EQ(q.overflow_count(), 0u);
}
