// SPDX-License-Identifier: MIT
#pragma once
// Per-contact history.
// PairContactStore<H>: history parallel to the neighbour pair list; on a list rebuild it is
//   transferred by particle-id key (a hash lookup; LAMMPS fix neigh/history likewise matches
//   partners by atom tag), so it survives rebuilds and reorders. A contact lives while each
//   step's pass touches it (a stamp per pair: one that ends costs nothing). Pairs are ordered with
//   id(i) < id(j), so the frame of an oriented history (Mindlin's displacement) never flips.
// WallContactStore<H>: history of sphere-wall contacts kept sorted by (wall slot, particle index,
//   key); the wall loop visits contacts in that same order, so each step is one linear merge.
//   Contacts that end lose their history, as in LIGGGHTS.
#include <granule/core/error.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>

#include <algorithm>
#include <cstdint>
#include <span>
#include <tuple>
#include <vector>

namespace granule {

namespace detail {
/// A contact history with its own serialisation (one holding heap data: std::vector, strings):
/// `template <class W> void write_state(W&) const` and `template <class R> void read_state(R&)`
/// with the checkpoint's writer and reader (put/get, put_vector/get_vector). Others are stored
/// bytewise (they must then be trivially copyable or a State of numbers: io/checkpoint.hpp).
template <class H, class W, class R>
concept SelfSerialisingHistory = requires(const H& ch, H& h, W& w, R& r) {
  ch.write_state(w);
  h.read_state(r);
};
template <class W, class H, class A>
void write_histories(W& w, const std::vector<H, A>& v) {
  if constexpr (requires(const H& h) { h.write_state(w); }) {
    w.template put<std::uint64_t>(v.size());
    for (const H& h : v) h.write_state(w);
  } else {
    w.put_vector(v);
  }
}
template <class R, class H, class A>
void read_histories(R& r, std::vector<H, A>& v) {
  if constexpr (requires(H& h) { h.read_state(r); }) {
    const auto n = r.template get<std::uint64_t>();
    if (n > r.remaining()) throw Error("checkpoint: truncated (more contact histories than bytes)");
    v.assign(static_cast<std::size_t>(n), H{});
    for (H& h : v) h.read_state(r);
  } else {
    r.get_vector(v);
  }
}
}  // namespace detail

template <class H>
class PairContactStore {
 public:
  struct Key {
    std::uint64_t a, b;
    auto operator<=>(const Key&) const = default;
  };
  struct Saved {
    Key key;
    H history;
  };

  /// Transfers history to a new pair list: the active entries go into an open-addressing hash
  /// table keyed by the pair's ids, each new pair looks its key up (expected O(1)).
  void remap(std::span<const PairIndex> pairs, const ParticleStore& ps) {
    saved_.clear();
    for (std::size_t k = 0; k < keys_.size(); ++k)
      if (active(k)) saved_.push_back({keys_[k], hist_[k]});
    std::size_t cap = 16;
    while (cap < 2 * saved_.size()) cap *= 2;  // load factor <= 1/2
    const std::size_t mask = cap - 1;
    if (table_.capacity() < cap) table_.reserve(std::max(cap, 2 * table_.capacity()));
    table_.assign(cap, empty_slot);
    for (std::size_t q = 0; q < saved_.size(); ++q) {
      std::size_t h = slot_of(saved_[q].key) & mask;
      while (table_[h] != empty_slot) h = (h + 1) & mask;
      table_[h] = static_cast<std::uint32_t>(q);
    }
    const std::size_t m = pairs.size();
    keys_.resize(m);
    hist_.resize(m);
    stamp_.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      const Key key{ps.id[pairs[k].i], ps.id[pairs[k].j]};
      keys_[k] = key;
      hist_[k] = H{};
      stamp_[k] = 0;
      if (saved_.empty()) continue;
      for (std::size_t h = slot_of(key) & mask; table_[h] != empty_slot; h = (h + 1) & mask) {
        const Saved& e = saved_[table_[h]];
        if (e.key == key) {
          hist_[k] = e.history;
          stamp_[k] = now_;
          break;
        }
      }
    }
  }
  /// Starts a force pass (a step's contact tests): every pair the pass does not touch() has
  /// ended at its end. So a contact that ends needs no call: most candidates a step tests do
  /// not touch, and a release per such test was a store (and, before, a test) per candidate.
  /// Between passes, active(k) = pair k was touched in the last pass (or carried by remap, or
  /// touched outside a pass).
  void begin_pass() {
    if (now_ == ~std::uint32_t{0}) renumber();  // the stamps would wrap after 4e9 passes
    prev_ = now_++;
  }
  /// Renumbers the stamps from the smallest ones (the same active pairs, the same state for the
  /// next pass); begin_pass does it before the stamps wrap.
  void renumber() {
    for (auto& s : stamp_) s = s == now_ ? 2u : 0u;
    now_ = 2, prev_ = 1;
  }
  /// History of pair k, started fresh if the pair was not in contact (touched in the previous
  /// pass, or already in this one).
  H& touch(std::size_t k) {
    if (stamp_[k] != now_ && stamp_[k] != prev_) hist_[k] = H{};
    stamp_[k] = now_;
    return hist_[k];
  }
  /// Hints the cache that pair k's stamp and history are about to be touched (no effect on
  /// the state). The Simulation calls it for a slice's contacts right after the narrow phase
  /// found them: with a list larger than the cache the kernel otherwise waits on these loads.
  void prefetch(std::size_t k) const {
    __builtin_prefetch(stamp_.data() + k, 1);
    const char* h = reinterpret_cast<const char*>(hist_.data() + k);
    __builtin_prefetch(h, 1);
    __builtin_prefetch(h + sizeof(H) - 1, 1);  // (an entry may straddle two lines)
  }
  void release(std::size_t k) { stamp_[k] = 0; }
  bool active(std::size_t k) const { return stamp_[k] == now_; }
  const H& history(std::size_t k) const { return hist_[k]; }
  std::size_t size() const { return keys_.size(); }
  const Key& key(std::size_t k) const { return keys_[k]; }
  /// Checkpoint support: the list-parallel state (scratch buffers are not state).
  template <class W>
  void write_state(W& w) const {
    w.put_vector(keys_);
    detail::write_histories(w, hist_);
    std::vector<std::uint8_t> active(stamp_.size());  // the file keeps a flag per pair
    for (std::size_t k = 0; k < stamp_.size(); ++k) active[k] = this->active(k) ? 1 : 0;
    w.put_vector(active);
  }
  template <class R>
  void read_state(R& r) {
    r.get_vector(keys_);
    detail::read_histories(r, hist_);
    std::vector<std::uint8_t> active;
    r.get_vector(active);
    if (hist_.size() != keys_.size() || active.size() != keys_.size())
      throw Error("checkpoint: inconsistent pair contact history");
    stamp_.resize(active.size());
    for (std::size_t k = 0; k < active.size(); ++k) stamp_[k] = active[k] != 0 ? now_ : 0u;
  }
  /// Active contacts as (id_a, id_b, history), sorted by key (checkpoints, inspection).
  std::vector<Saved> active_entries() const {
    std::vector<Saved> out;
    for (std::size_t k = 0; k < keys_.size(); ++k)
      if (active(k)) out.push_back({keys_[k], hist_[k]});
    std::sort(out.begin(), out.end(), [](const Saved& x, const Saved& y) { return x.key < y.key; });
    return out;
  }

 private:
  std::vector<Key> keys_;
  std::vector<H> hist_;
  // per pair, the pass that last touched it (0: none); now_ is the current (or last) pass,
  // prev_ the one before (0 is neither: now_ >= 2)
  std::vector<std::uint32_t> stamp_;
  std::uint32_t now_ = 2, prev_ = 1;
  static constexpr std::uint32_t empty_slot = 0xffffffffu;
  /// Hash of a key (a multiplicative mix of the two ids; the low bits index the table).
  static std::size_t slot_of(const Key& k) {
    std::uint64_t h = k.a * 0x9e3779b97f4a7c15ull ^ (k.b + 0x632be59bd9b4e019ull) * 0xbf58476d1ce4e5b9ull;
    h ^= h >> 31;
    return static_cast<std::size_t>(h);
  }

  std::vector<Saved> saved_;
  std::vector<std::uint32_t> table_;  // remap's hash table: indices into saved_
};

template <class H>
class WallContactStore {
 public:
  struct Entry {
    std::uint32_t slot;
    Index particle;
    std::uint32_t key;
    H history;
  };

  /// Starts a pass over all wall contacts by `team` threads. Each thread t visits the walls in
  /// slot order, and for each wall its own particle range [lo_t, hi_t) in ascending order,
  /// after begin_slot(t, slot, lo_t). end() then stores the contacts in (slot, particle, key)
  /// order: for each slot, thread 0's, then thread 1's, ... (the ranges are ascending). With
  /// one thread, begin_slot is optional: find() may simply run over everything in order.
  void begin(int team = 1) {
    team_ = static_cast<std::size_t>(team < 1 ? 1 : team);
    if (lanes_.size() < team_) lanes_.resize(team_);
    for (std::size_t t = 0; t < team_; ++t) {
      lanes_[t].next.clear();
      lanes_[t].segments.clear();
      lanes_[t].cursor = 0;
    }
  }
  /// Thread t starts wall `slot` at particle index lo.
  void begin_slot(int t, std::uint32_t slot, Index lo) {
    Lane& lane = lanes_[static_cast<std::size_t>(t)];
    const auto q = std::make_tuple(slot, lo, std::uint32_t{0});
    lane.cursor = static_cast<std::size_t>(
        std::lower_bound(entries_.begin(), entries_.end(), q,
                         [](const Entry& e, const auto& k) { return std::tie(e.slot, e.particle, e.key) < k; }) -
        entries_.begin());
    lane.segments.push_back(lane.next.size());
  }
  /// History of this contact: carried over if it existed at the last pass, else fresh.
  H& find(std::uint32_t slot, Index particle, std::uint32_t key) {
    return lanes_[0].next[find_index(0, slot, particle, key)].history;
  }
  /// As find(), for thread t, returning the entry's position in t's pass; pending(t, q) is its
  /// history, valid until t's next find (which may grow the buffer).
  std::size_t find_index(int t, std::uint32_t slot, Index particle, std::uint32_t key) {
    Lane& lane = lanes_[static_cast<std::size_t>(t)];
    const auto q = std::tie(slot, particle, key);
    std::size_t& c = lane.cursor;
    while (c < entries_.size() && std::tie(entries_[c].slot, entries_[c].particle, entries_[c].key) < q) ++c;
    if (c < entries_.size() && std::tie(entries_[c].slot, entries_[c].particle, entries_[c].key) == q)
      lane.next.push_back(entries_[c]);
    else
      lane.next.push_back({slot, particle, key, H{}});
    return lane.next.size() - 1;
  }
  H& pending(int t, std::size_t q) { return lanes_[static_cast<std::size_t>(t)].next[q].history; }
  /// Ends the pass: commit (a real step) or discard (a set-up force evaluation).
  void end(bool commit) {
    if (!commit) return;
    if (team_ == 1) {  // one thread visited everything in order already
      entries_.swap(lanes_[0].next);
      return;
    }
    merged_.clear();
    const std::size_t slots = lanes_[0].segments.size();
    for (std::size_t s = 0; s < slots; ++s)
      for (std::size_t t = 0; t < team_; ++t) {
        const Lane& lane = lanes_[t];
        const std::size_t a = lane.segments[s];
        const std::size_t b = s + 1 < lane.segments.size() ? lane.segments[s + 1] : lane.next.size();
        merged_.insert(merged_.end(), lane.next.begin() + static_cast<std::ptrdiff_t>(a),
                       lane.next.begin() + static_cast<std::ptrdiff_t>(b));
      }
    entries_.swap(merged_);
  }
  void clear() { entries_.clear(); }
  /// Replaces the stored contacts (checkpoint restore); they are re-sorted.
  void restore(std::vector<Entry> entries) {
    entries_ = std::move(entries);
    sort();
  }
  std::size_t size() const { return entries_.size(); }
  const std::vector<Entry>& entries() const { return entries_; }

  /// The particle at `last` moved to `i`, and the one at `i` was removed.
  void on_remove(Index i, Index last) {
    std::erase_if(entries_, [i](const Entry& e) { return e.particle == i; });
    for (auto& e : entries_)
      if (e.particle == last) e.particle = i;
    sort();
  }
  /// Particles were permuted: new index k holds old index order[k].
  void on_permute(std::span<const Index> order) {
    new_of_old_.resize(order.size());  // member buffer: no allocation once grown
    for (std::size_t k = 0; k < order.size(); ++k) new_of_old_[order[k]] = static_cast<Index>(k);
    for (auto& e : entries_) e.particle = new_of_old_[e.particle];
    sort();
  }

 private:
  void sort() {
    std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
      return std::tie(a.slot, a.particle, a.key) < std::tie(b.slot, b.particle, b.key);
    });
  }
  struct alignas(64) Lane {  // one thread's; own cache lines (cursor and next are written per contact)
    std::vector<Entry> next;             // this pass's contacts of the thread, in visit order
    std::vector<std::size_t> segments;   // where each wall slot starts in `next`
    std::size_t cursor = 0;              // merge position in entries_
  };
  std::vector<Entry> entries_, merged_;
  std::vector<Lane> lanes_ = std::vector<Lane>(1);
  std::size_t team_ = 1;
  std::vector<Index> new_of_old_;
};

}  // namespace granule
