// skelcap's own 3D Delaunay triangulation, written for the medial-axis stage
// (paper §3: the Voronoi centres of the surface points are the circumcentres
// of their Delaunay tetrahedra).
//
// Why not CGAL: CGAL's Delaunay_triangulation_3 takes ~8.7 ms for the ~2000
// surface points of a body on one core, over the stage's 4 ms budget, and
// allocates ~800 times per frame (docs/results/medial.md has the benchmark).
// This one is a plain incremental Bowyer-Watson on flat arrays:
//  - insertion order: BRIO rounds (each point lands in the last round with
//    probability 1/2, the one before with 1/4, ...), each round in 3D Hilbert
//    curve order (10 bits per axis over the bounding box), sorted by a radix
//    sort of the (round, Hilbert index) keys;
//  - point location: a visibility walk from the last created tetrahedron
//    (random first face, never back through the face it came from; the AVX2
//    kernel filters a tetrahedron's four faces at once, in lanes, and picks
//    the first exit in the same random order without a branch per face);
//  - the conflict region (tetrahedra whose circumsphere contains the point) by
//    a breadth-first search from the located one, replaced by the star of the
//    point over its boundary;
//  - the convex hull is closed by "ghost" tetrahedra that share one infinite
//    vertex, so no bounding box points ever enter the result;
//  - predicates: orientation and in-sphere evaluated in doubles with a forward
//    error bound (semi-static filter) and an exact CGAL::Mpzf fallback;
//  - degeneracies (4 coplanar points on a hull face, 5 cospherical points) are
//    resolved by symbolic perturbation: point q is lifted above the
//    paraboloid by eps^rank(q) with the lexicographically (x, y, z) largest
//    point lifted most. The result is then the unique Delaunay triangulation
//    of the perturbed points: it depends on the point set only (not on the
//    insertion order), it has no flat tetrahedron, and every circumsphere is
//    empty of the other points in the closed-ball sense up to the perturbation.
//  - buffers (points, order, tetrahedra, free list, search stacks, the edge
//    table) are kept between calls: a warm Build on a similar point count
//    allocates nothing (except in the rare exact fallback, when a number
//    outgrows Mpzf's inline limbs).
// Duplicate points are inserted once (the later copies are skipped).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "skelcap/core/types.h"

// The insertion kernel's AVX2 + BMI copy (delaunay3.cc) exists on x86-64 with
// GCC or Clang; elsewhere only the baseline one.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SKELCAP_DELAUNAY3_AVX2 1
#define SKELCAP_DELAUNAY3_AVX2_TARGET __attribute__((target("avx2,bmi,bmi2")))
#else
#define SKELCAP_DELAUNAY3_AVX2 0
#endif

namespace skelcap {

struct Delaunay3Options {
  // Seed of the BRIO round assignment (any value; the triangulation itself
  // does not depend on it, only its cost and the output order do).
  uint32_t seed = 0x5eed;
  // Number of bits per axis of the Hilbert insertion order, [1, 12].
  int hilbert_bits = 10;
  // On x86-64: run the insertion kernel compiled for AVX2 + BMI1/2 when the
  // CPU has them (checked at run time; ~3 % faster per Build on a body's
  // surface points, and its walk's face tests in lanes another ~5 %). false
  // forces the baseline x86-64 kernel, the path of CPUs without them. Both
  // give identical tetrahedra, in the same order, and
  // identical counters (tested); SKELCAP_MEDIAL_NO_AVX=1 in the environment
  // (read once per process) forces the baseline kernel too.
  bool use_avx2 = true;
  void Check() const;
};

struct Delaunay3Summary {
  int num_input_points = 0;
  int num_vertices = 0;    // distinct points in the triangulation
  int num_duplicates = 0;  // skipped copies
  int dimension = -1;      // 3 when the points span a volume; else -1..2 and no tetrahedra
  int num_tetrahedra = 0;  // finite tetrahedra
  // Counters of the last Build (cost diagnostics).
  long long num_walk_steps = 0;
  long long num_cells_created = 0;   // tetrahedra made (finite and ghost), all insertions
  long long num_conflict_tests = 0;  // in-sphere / hull-side tests of the conflict searches
  long long num_orient_exact = 0;    // orientation tests that needed the exact fallback
  long long num_insphere_exact = 0;  // in-sphere tests that needed the exact fallback
  long long num_perturbed = 0;       // exact zeros resolved by the perturbation
  bool avx2 = false;                 // the AVX2 + BMI kernel ran (Delaunay3Options::use_avx2)
};

namespace delaunay3_internal {
// Sorts `keys` ascending, exactly as std::sort, for keys whose low
// `index_bits` bits are their position in `keys` as given (so all are
// distinct and, above those bits, at most `key_bits` bits are set): a radix
// sort of the bits above the index, stable (equal digits keep the index
// order); std::sort below 256 keys. `scratch` is a reused buffer (no
// allocation once it holds keys.size()). Delaunay3's insertion order; exposed
// for tests.
void RadixSortKeys(std::span<uint64_t> keys, int index_bits, int key_bits,
                   std::vector<uint64_t>* scratch);
}  // namespace delaunay3_internal

class Delaunay3 {
 public:
  explicit Delaunay3(const Delaunay3Options& options = {});

  // Triangulates `points` (world, metres; any finite values; duplicates
  // allowed). Replaces the previous result. Throws skelcap::Error when a point
  // is not finite or there are more than 2^24 points.
  Delaunay3Summary Build(std::span<const Vec3> points);

  // Adds `points` to the last Build's triangulation, incrementally: the k-th
  // one gets id (number of points so far) + k in tetrahedra(), after the
  // Build's points and those of earlier Insert calls. The tetrahedra are
  // those of a Build of all the points in that order (the perturbation
  // depends on the point set only), in another order. Returns the summary of
  // all the points: the counters add this call's work to the Build's. A Build
  // whose points spanned no volume is redone with all the points. Same
  // requirements as Build.
  Delaunay3Summary Insert(std::span<const Vec3> points);

  // The finite tetrahedra of the last Build, as indices into its `points`,
  // positively oriented: (p1 - p0) . ((p2 - p0) x (p3 - p0)) > 0 (exactly).
  const std::vector<std::array<int, 4>>& tetrahedra() const { return tets_; }

  // Capacity of the internal buffers in bytes (for allocation checks).
  size_t BufferCapacityBytes() const;

  // Exact predicates on doubles (filtered, exact fallback), exposed for tests.
  // Orient: sign of (b - a) . ((c - a) x (d - a)).
  static int Orient(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
  // InSphere: +1 when e is strictly inside the circumsphere of (a, b, c, d)
  // (which must be positively oriented), -1 outside, 0 on it.
  static int InSphere(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const Vec3& e);

 private:
  // Points and cells aligned to their size, so that none straddles two
  // cache lines (a large vector's storage from malloc starts 16 bytes past a
  // page: half of 32-byte records would straddle).
  struct alignas(32) P3 {
    double x, y, z;
  };
  struct alignas(32) Cell {
    int v[4];  // vertex ids (sorted order), kInfinite for the ghost vertex, v[0] = kDead if free
    int n[4];  // neighbour across face i (opposite v[i]) as cell * 4 + face index in that cell
  };
  static constexpr int kInfinite = -1;
  static constexpr int kDead = -2;

  void SortPoints(std::span<const Vec3> points);
  bool MakeFirstTetrahedron(Delaunay3Summary* s);
  // The insertion kernel (delaunay3_kernel.inc), one copy per instruction
  // set: inserts every point not inserted yet, in the sorted order.
  void InsertAllBase(Delaunay3Summary* s);
  void InsertBase(int p, Delaunay3Summary* s);
  int LocateBase(int p, int start, Delaunay3Summary* s);
  bool InConflictBase(int cell, int p, Delaunay3Summary* s);
#if SKELCAP_DELAUNAY3_AVX2
  SKELCAP_DELAUNAY3_AVX2_TARGET void InsertAllAvx2(Delaunay3Summary* s);
  SKELCAP_DELAUNAY3_AVX2_TARGET void InsertAvx2(int p, Delaunay3Summary* s);
  SKELCAP_DELAUNAY3_AVX2_TARGET int LocateAvx2(int p, int start, Delaunay3Summary* s);
  SKELCAP_DELAUNAY3_AVX2_TARGET bool InConflictAvx2(int cell, int p, Delaunay3Summary* s);
#endif
  bool PerturbedInSphere(const int v[4], int p, Delaunay3Summary* s);
  bool CoplanarHullConflict(const int v[4], int inf_pos, int p, Delaunay3Summary* s);
  // A free cell (the free list's last, else a new one). Reallocates cells_
  // unless ReserveCells(n) was called for the n cells made since.
  int NewCell();
  void ReserveCells(size_t n);
  // The star of a new point: star = BeginStar(#cells), star.Add for each new
  // cell (whose vertices and outer neighbour are set), then star.Link(). The
  // linker holds working copies of the members it touches (so the loops keep
  // them in registers); the cells must not move in between (ReserveCells).
  struct StarLinker;
  StarLinker BeginStar(size_t num_cells);
  bool LexLess(int a, int b) const;
  int OrientIds(int a, int b, int c, int d, Delaunay3Summary* s) const;

  Delaunay3Options options_;
  bool avx2_ = false;             // use_avx2 and the CPU has AVX2 + BMI1/2
  std::vector<P3> pts_;           // sorted order
  std::vector<int> input_index_;  // sorted id -> input index
  std::vector<uint64_t> keys_, keys_scratch_;
  std::vector<Cell> cells_;
  // Per cell: 2 * stamp = in conflict, 2 * stamp + 1 = not (one byte, so the
  // marks of ~16 k cells stay in L1; cleared when the stamp wraps).
  std::vector<uint8_t> mark_;
  uint32_t stamp_ = 0;
  std::vector<int> free_;
  // Search buffers, used as raw arrays: their size is their capacity (grown
  // by doubling, never shrunk), the entries in use are counted locally.
  std::vector<int> stack_, conflict_, boundary_;
  // The star being linked: each new cell, its apex position and, per face
  // through the apex (kOthers order), the edge-table entry of its twin.
  struct StarCell {
    int cell, apex;
    int twin[3];
  };
  std::vector<StarCell> star_;
  // Per vertex (id + 1, so the ghost vertex is 0) a local index valid when
  // its stamp == vertex_stamp_; a local-id square table of faces.
  struct VertexSlot {
    uint32_t stamp;
    int local;
  };
  std::vector<VertexSlot> vertex_slot_;
  uint32_t vertex_stamp_ = 0;
  std::vector<int> edge_face_;
  int edge_dim_ = 0;
  std::vector<uint8_t> inserted_;
  std::vector<std::array<int, 4>> tets_;
  // The Build (and Insert) calls' result so far; the input points when the
  // Build had no volume (Insert then rebuilds).
  Delaunay3Summary summary_;
  std::vector<Vec3> flat_points_;
  std::vector<uint64_t> insert_keys_;
  void CollectTetrahedra();
  int last_cell_ = 0;
  uint32_t rng_ = 1;
};

}  // namespace skelcap
