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

TEST(SpscQueue, FrontLatestGivesTheNewestInPlaceUntilPopFront) {
  SpscQueue<int, 4> q;
  EXPECT_EQ(q.front_latest(), nullptr);
  q.push(1);
  q.push(2);
  q.push(3);
  int* newest = q.front_latest();
  ASSERT_NE(newest, nullptr);
  EXPECT_EQ(*newest, 3);  // the older two are dropped, as pop_latest drops them
  EXPECT_EQ(q.size(), 1u);
  *newest = 30;           // amended in place
  EXPECT_EQ(*q.front_latest(), 30);
  q.pop_front();
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.front_latest(), nullptr);
}

TEST(SpscQueue, AFullReplaceLatestQueueNeverOverwritesTheMessageHeldInPlace) {
  SpscQueue<int, 2, OverflowPolicy::kReplaceLatest> q;
  q.push(1);
  int* held = q.front_latest();
  ASSERT_NE(held, nullptr);
  EXPECT_TRUE(q.push(2));
  EXPECT_FALSE(q.push(3));  // full: replaces 2, the newest, not the held 1
  EXPECT_EQ(*held, 1);
  q.pop_front();
  int v = 0;
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 3);
}

TEST(SpscQueue, AClaimedSlotIsPublishedByCommitLikeAPush) {
  SpscQueue<int, 2, OverflowPolicy::kReplaceLatest> q;
  q.claim() = 1;
  EXPECT_TRUE(q.empty());  // nothing is visible before the commit
  EXPECT_TRUE(q.commit());
  q.claim() = 2;
  EXPECT_TRUE(q.commit());
  q.claim() = 3;             // full: the claimed slot is the newest message's
  EXPECT_FALSE(q.commit());  // replaced, and counted, as push() does
  EXPECT_EQ(q.overflow_count(), 1u);
  EXPECT_EQ(q.size(), 2u);
  int v = 0;
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 1);
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 3);
  EXPECT_TRUE(q.empty());
}

TEST(SpscQueue, AClaimOnAFullQueueNeverTouchesTheMessageHeldInPlace) {
  SpscQueue<int, 2, OverflowPolicy::kReplaceLatest> q;
  q.push(1);
  int* held = q.front_latest();
  ASSERT_NE(held, nullptr);
  q.claim() = 2;
  EXPECT_TRUE(q.commit());
  q.claim() = 3;
  EXPECT_FALSE(q.commit());
  EXPECT_EQ(*held, 1);
  q.pop_front();
  int v = 0;
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 3);
}
