// hull_internal::KeyMap (cone_set.h), the vertex-key map of the EPVH walk
// and of the mesh assembly: against std::map on keys like the hull's
// (PackKey of three plane ids), through several growths of the table.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "skelcap/hull/cone_set.h"

namespace skelcap::hull_internal {
namespace {

TEST(KeyMap, AgreesWithStdMapThroughGrowth) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> id(0, 3000);
  KeyMap<int> km;
  km.Reserve(10);  // small on purpose: the table grows several times
  std::map<uint64_t, int> ref;
  for (int k = 0; k < 20000; ++k) {
    const uint64_t key = PackKey(id(rng), id(rng), id(rng));
    const int add = k % 7 + 1;
    km.At(key) += add;
    ref[key] += add;
  }
  ASSERT_GT(ref.size(), 5000u);
  for (const auto& [key, v] : ref) {
    const int* got = km.Find(key);
    ASSERT_NE(got, nullptr) << key;
    EXPECT_EQ(*got, v) << key;
  }
  // Keys never inserted are not found, and Find does not insert them.
  int absent = 0;
  for (int k = 0; k < 2000; ++k) {
    const uint64_t key = PackKey(3001 + k, 5000 + k, 7000 + k);
    absent += km.Find(key) == nullptr;
  }
  EXPECT_EQ(absent, 2000);
  const KeyMap<int> empty;
  EXPECT_EQ(empty.Find(PackKey(1, 2, 3)), nullptr);
}

TEST(KeyMap, PackKeyIsOrderFreeAndUnpacks) {
  const int perms[6][3] = {{5, 9, 2}, {5, 2, 9}, {9, 5, 2}, {9, 2, 5}, {2, 5, 9}, {2, 9, 5}};
  for (const auto& p : perms) {
    EXPECT_EQ(PackKey(p[0], p[1], p[2]), PackKey(2, 5, 9));
    int out[3];
    UnpackKey(PackKey(p[0], p[1], p[2]), out);
    EXPECT_EQ(out[0], 2);
    EXPECT_EQ(out[1], 5);
    EXPECT_EQ(out[2], 9);
  }
}

}  // namespace
}  // namespace skelcap::hull_internal
