// Buckets of item ids in one array (compressed sparse rows), the spatial
// grids of the hull and medial stages: cells of a uniform grid, polar bins.
#pragma once

#include <cstddef>
#include <vector>

namespace skelcap {

// Fills the buckets in two passes over the same pairs: for_each(f) calls
// f(bucket, item) for every (bucket, item) pair, the same pairs in the same
// order on both calls (bucket in [0, num_buckets), num_buckets >= 0). After
// it, bucket k holds (*items)[(*start)[k] .. (*start)[k + 1]) in call order
// and start has num_buckets + 1 entries. *fill is scratch (the vectors keep
// their capacity: no allocation once warm).
template <typename ForEach>
void FillBuckets(int num_buckets, ForEach&& for_each, std::vector<int>* start,
                 std::vector<int>* items, std::vector<int>* fill) {
  start->assign(static_cast<std::size_t>(num_buckets) + 1, 0);
  for_each([&](int bucket, int) { ++(*start)[static_cast<std::size_t>(bucket) + 1]; });
  for (int k = 0; k < num_buckets; ++k) (*start)[k + 1] += (*start)[k];
  items->resize(static_cast<std::size_t>((*start)[num_buckets]));
  fill->assign(start->begin(), start->end() - 1);
  for_each([&](int bucket, int item) { (*items)[(*fill)[bucket]++] = item; });
}

}  // namespace skelcap
