#include "skelcap/core/buckets.h"

#include <gtest/gtest.h>

#include <random>
#include <utility>
#include <vector>

namespace skelcap {
namespace {

TEST(FillBuckets, EachBucketHoldsItsItemsInCallOrder) {
  // Pairs with empty buckets at the start, in the middle and at the end, and
  // an item in several buckets.
  const std::vector<std::pair<int, int>> pairs = {{3, 10}, {1, 11}, {3, 12}, {1, 13}, {6, 13}, {3, 14}};
  std::vector<int> start, items, fill;
  FillBuckets(
      8,
      [&](auto&& f) {
        for (const auto& [b, i] : pairs) f(b, i);
      },
      &start, &items, &fill);
  EXPECT_EQ(start, (std::vector<int>{0, 0, 2, 2, 5, 5, 5, 6, 6}));
  EXPECT_EQ(items, (std::vector<int>{11, 13, 10, 12, 14, 13}));
}

TEST(FillBuckets, MatchesAVectorPerBucketAndReusesItsScratch) {
  std::mt19937 rng(7);
  std::vector<int> start, items, fill;
  for (int round = 0; round < 3; ++round) {
    const int num_buckets = 50 + 20 * round;
    std::vector<std::pair<int, int>> pairs;
    for (int i = 0; i < 1000; ++i)
      pairs.emplace_back(static_cast<int>(rng() % static_cast<unsigned>(num_buckets)), i);
    std::vector<std::vector<int>> expected(num_buckets);
    for (const auto& [b, i] : pairs) expected[b].push_back(i);
    FillBuckets(
        num_buckets,
        [&](auto&& f) {
          for (const auto& [b, i] : pairs) f(b, i);
        },
        &start, &items, &fill);
    ASSERT_EQ(start.size(), static_cast<size_t>(num_buckets) + 1);
    for (int b = 0; b < num_buckets; ++b)
      EXPECT_EQ(std::vector<int>(items.begin() + start[b], items.begin() + start[b + 1]), expected[b])
          << "bucket " << b << ", round " << round;
  }
}

TEST(FillBuckets, NoPairsGiveEmptyBuckets) {
  std::vector<int> start = {5, 5}, items = {1, 2}, fill;
  FillBuckets(3, [](auto&&) {}, &start, &items, &fill);
  EXPECT_EQ(start, (std::vector<int>{0, 0, 0, 0}));
  EXPECT_TRUE(items.empty());
}

}  // namespace
}  // namespace skelcap
