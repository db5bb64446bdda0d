// The insertion kernel of Delaunay3 (the point location, the conflict test,
// the insertion, the loop over the points), included by delaunay3.cc once per
// instruction set: SKELCAP_D3_KERNEL(name) names the copy's member functions
// and SKELCAP_D3_TARGET is its target attribute (see delaunay3.cc). It uses
// the predicates, tables and StarLinker defined there before the inclusion.
// Not a header: it has no include guard on purpose.

SKELCAP_D3_TARGET int Delaunay3::SKELCAP_D3_KERNEL(Locate)(int p, int start, Delaunay3Summary* s) {
  int c = start;
  for (int i = 0; i < 4; ++i)
    if (cells_[c].v[i] == kInfinite) c = cells_[c].n[i] >> 2;
  int from = -1;
  const double* pp = &pts_[p].x;
  for (;;) {
    const Cell& cell = cells_[c];
    if ((cell.v[0] | cell.v[1] | cell.v[2] | cell.v[3]) < 0) return c;  // a ghost
    rng_ ^= rng_ << 13;
    rng_ ^= rng_ >> 17;
    rng_ ^= rng_ << 5;
    const int r = static_cast<int>(rng_ & 3u);
    const double* q[4] = {&pts_[cell.v[0]].x, &pts_[cell.v[1]].x, &pts_[cell.v[2]].x,
                          &pts_[cell.v[3]].x};
#if SKELCAP_D3_WALK_LANES
    // The double filter of the four faces at once, in lanes (the face the
    // walk leaves by is random, so a branch per test mispredicts often);
    // bit i of neg / und: p is beyond face i / face i is undecided.
    unsigned neg, und;
    OrientFilterBits4(q, pp, &neg, &und);
    // The faces in the walk's order (r, r + 1, ...) without the one it came
    // through: bit t of the rotated masks is face (r + t) & 3.
    const unsigned valid = from < 0 ? 15u : 15u & ~(1u << from);
    neg &= valid;
    und &= valid;
    const unsigned rneg = ((neg >> r) | (neg << (4 - r))) & 15u;
    const unsigned rund = ((und >> r) | (und << (4 - r))) & 15u;
    int next = -1;
    if (rund == 0 || (rneg != 0 && std::countr_zero(rneg) < std::countr_zero(rund))) [[likely]] {
      // Decided by the double filter up to the first face p is beyond (the
      // sequential order below would not test the undecided ones after it).
      if (rneg == 0) return c;
      next = cell.n[(r + std::countr_zero(rneg)) & 3];
    } else {
      // An undecided face comes first: the sequential order, the undecided
      // faces through the later stages (and counted, as OrientF does).
      for (int t = 0; t < 4; ++t) {
        const int i = (r + t) & 3;
        if (!(valid >> i & 1u)) continue;
        if (neg >> i & 1u) {
          next = cell.n[i];
          break;
        }
        if (!(und >> i & 1u)) continue;
        const double* w[4] = {q[0], q[1], q[2], q[3]};
        w[i] = pp;
        if (OrientLater(w[0], w[1], w[2], w[3], &s->num_orient_exact) < 0) {
          next = cell.n[i];
          break;
        }
      }
      if (next < 0) return c;
    }
#else
    int next = -1;
    for (int t = 0; t < 4; ++t) {
      const int i = (r + t) & 3;
      if (i == from) continue;
      const double* w[4] = {q[0], q[1], q[2], q[3]};
      w[i] = pp;
      if (OrientF(w[0], w[1], w[2], w[3], &s->num_orient_exact) < 0) {
        next = cell.n[i];
        break;
      }
    }
    if (next < 0) return c;
#endif
    c = next >> 2;
    from = next & 3;
    ++s->num_walk_steps;
  }
}

SKELCAP_D3_TARGET bool Delaunay3::SKELCAP_D3_KERNEL(InConflict)(int c, int p, Delaunay3Summary* s) {
  const Cell& cell = cells_[c];
  const double* pp = &pts_[p].x;
  if ((cell.v[0] | cell.v[1] | cell.v[2] | cell.v[3]) >= 0) {
    const double* q[4] = {&pts_[cell.v[0]].x, &pts_[cell.v[1]].x, &pts_[cell.v[2]].x,
                          &pts_[cell.v[3]].x};
    const int in = InSphereF(q, pp, &s->num_insphere_exact);
    if (in != 0) return in > 0;
    return PerturbedInSphere(cell.v, p, s);
  }
  int inf_pos = 0;
  while (cell.v[inf_pos] != kInfinite) ++inf_pos;
  const double* q[4];
  for (int i = 0; i < 4; ++i) q[i] = i == inf_pos ? pp : &pts_[cell.v[i]].x;
  const int o = OrientF(q[0], q[1], q[2], q[3], &s->num_orient_exact);
  if (o != 0) return o > 0;
  return CoplanarHullConflict(cell.v, inf_pos, p, s);
}

SKELCAP_D3_TARGET void Delaunay3::SKELCAP_D3_KERNEL(Insert)(int p, Delaunay3Summary* s) {
  const int c0 = SKELCAP_D3_KERNEL(Locate)(p, last_cell_, s);
  {
    const Cell& cell = cells_[c0];
    const P3& pp = pts_[p];
    for (int i = 0; i < 4; ++i) {
      if (cell.v[i] < 0) continue;
      const P3& q = pts_[cell.v[i]];
      if (q.x == pp.x && q.y == pp.y && q.z == pp.z) {
        ++s->num_duplicates;
        return;
      }
    }
  }
  if (stamp_ >= 127) {
    std::fill(mark_.begin(), mark_.end(), uint8_t{0});
    stamp_ = 0;
  }
  ++stamp_;
  const uint8_t in_mark = static_cast<uint8_t>(2 * stamp_);
  const uint8_t out_mark = static_cast<uint8_t>(2 * stamp_ + 1);
  // The search works on local copies of the members (the byte-sized mark
  // stores may alias anything, which would reload every member after each).
  const Cell* const cells = cells_.data();
  uint8_t* const mark = mark_.data();
  int *stack = stack_.data(), *conflict = conflict_.data(), *boundary = boundary_.data();
  size_t num_stack = 0, num_conflict = 0, num_boundary = 0;
  auto append = [](std::vector<int>& buffer, int*& data, size_t& size, int x) {
    if (size == buffer.size()) [[unlikely]] {
      buffer.resize(std::max<size_t>(64, 2 * buffer.size()));
      data = buffer.data();
    }
    data[size++] = x;
  };
  long long num_tests = 0;
  mark[c0] = in_mark;
  append(conflict_, conflict, num_conflict, c0);
  append(stack_, stack, num_stack, c0);
  while (num_stack > 0) {
    const int c = stack[--num_stack];
    // The 4 neighbours are distinct cells: their tests are independent, so
    // all are done before any result is branched on.
    int nbs[4];
    uint8_t ms[4];
    for (int i = 0; i < 4; ++i) {
      nbs[i] = cells[c].n[i] >> 2;
      ms[i] = mark[nbs[i]];
    }
    for (int i = 0; i < 4; ++i) {
      if (ms[i] != in_mark && ms[i] != out_mark) {
        ++num_tests;
        ms[i] = SKELCAP_D3_KERNEL(InConflict)(nbs[i], p, s) ? in_mark : out_mark;
      }
    }
    for (int i = 0; i < 4; ++i) {
      const int nb = nbs[i];
      if (ms[i] == in_mark) {
        if (mark[nb] == in_mark) continue;
        // Its neighbours are tested soon (a stack): start loading them.
        for (int j = 0; j < 4; ++j) __builtin_prefetch(&cells[cells[nb].n[j] >> 2]);
        mark[nb] = in_mark;
        append(conflict_, conflict, num_conflict, nb);
        append(stack_, stack, num_stack, nb);
        continue;
      }
      mark[nb] = out_mark;
      append(boundary_, boundary, num_boundary, c * 4 + i);
    }
  }
  s->num_conflict_tests += num_tests;
  // The star of p over the boundary of its conflict region. Conflict cells
  // are freed only afterwards, so their data stay readable.
  ReserveCells(num_boundary);
  StarLinker star = BeginStar(num_boundary);
  Cell* const out = cells_.data();
  for (size_t k = 0; k < num_boundary; ++k) {
    const int b = boundary[k];
    const int c = b >> 2, i = b & 3;
    const int nc = NewCell();
    // Copy, then patch in place (patching a stack copy first stalls the
    // 16-byte copy on store forwarding); n[k != i] are set by Link.
    Cell& cell = out[nc];
    cell = out[c];
    cell.v[i] = p;
    const int outside = cell.n[i];
    out[outside >> 2].n[outside & 3] = nc * 4 + i;
    star.Add(nc, i);
  }
  s->num_cells_created += static_cast<long long>(num_boundary);
  star.Link();
  for (size_t k = 0; k < num_conflict; ++k) {
    const int c = conflict[k];
    out[c].v[0] = kDead;
    free_.push_back(c);
  }
  last_cell_ = star.star[star.size - 1].cell;
}

SKELCAP_D3_TARGET void Delaunay3::SKELCAP_D3_KERNEL(InsertAll)(Delaunay3Summary* s) {
  const int n = static_cast<int>(pts_.size());
  for (int p = 0; p < n; ++p)
    if (!inserted_[p]) SKELCAP_D3_KERNEL(Insert)(p, s);
}
