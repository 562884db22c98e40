// SPDX-License-Identifier: MIT
#pragma once
// WallSet<Ws...>: the walls of a simulation, one vector per wall type (no virtual calls: loops
// run type by type). Each wall has a material and an enabled flag; WallId is stable.
// The iteration order (type, then index within the type) is fixed, and contact history is keyed
// by it (slot = type << 24 | index).
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/cone_frustum.hpp>
#include <granule/geometry/cylinder.hpp>
#include <granule/geometry/disk.hpp>
#include <granule/geometry/plane.hpp>
#include <granule/geometry/wall_contact.hpp>

#include <cstdint>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace granule {

template <class... Ws>
class WallSet {
  static_assert((check_wall<Ws>() && ...));
  static_assert(sizeof...(Ws) < 256, "at most 255 wall types");

 public:
  template <class W>
  static constexpr bool holds = (std::is_same_v<W, Ws> || ...);

  template <class W>
    requires holds<W>
  WallId add(W wall, MaterialId material) {
    if constexpr (PreparedWall<W>) wall.prepare();
    auto& vec = std::get<std::vector<Entry<W>>>(walls_);
    const auto type = static_cast<std::uint32_t>(type_index<W>());
    index_.push_back({type, static_cast<std::uint32_t>(vec.size())});
    vec.push_back({std::move(wall), to_underlying(material), true});
    return WallId{static_cast<std::uint32_t>(index_.size() - 1)};
  }

  std::size_t size() const { return index_.size(); }

  void set_enabled(WallId id, bool on) {
    visit(id, [on](auto& e) { e.enabled = on; });
  }
  bool enabled(WallId id) const {
    bool r = false;
    const_cast<WallSet*>(this)->visit(id, [&r](auto& e) { r = e.enabled; });
    return r;
  }
  std::uint32_t material(WallId id) const {
    std::uint32_t r = 0;
    const_cast<WallSet*>(this)->visit(id, [&r](auto& e) { r = e.material; });
    return r;
  }
  /// Access to a wall of known type (to move it, for instance).
  template <class W>
    requires holds<W>
  W& get(WallId id) {
    check(id);
    const auto [type, local] = index_[to_underlying(id)];
    if (type != type_index<W>()) throw ConfigError("wall id does not hold the requested type");
    return std::get<std::vector<Entry<W>>>(walls_)[local].wall;
  }
  /// History slot of a wall id (type << 24 | index within type).
  std::uint32_t slot(WallId id) const {
    check(id);
    return index_[to_underlying(id)].first << 24 | index_[to_underlying(id)].second;
  }
  WallId id_of_slot(std::uint32_t slot) const {
    for (std::size_t g = 0; g < index_.size(); ++g)
      if ((index_[g].first << 24 | index_[g].second) == slot) return WallId{static_cast<std::uint32_t>(g)};
    throw ConfigError("unknown wall slot");
  }

  /// Calls f(wall, slot, material) for every enabled wall, type by type, in slot order.
  template <class F>
  void for_each_enabled(F&& f) const {
    for_each_type([&]<class W>(const std::vector<Entry<W>>& vec) {
      const std::uint32_t type = type_index<W>();
      for (std::size_t k = 0; k < vec.size(); ++k)
        if (vec[k].enabled) f(vec[k].wall, type << 24 | static_cast<std::uint32_t>(k), vec[k].material);
    });
  }
  /// Moves every wall that has a prescribed motion (a member `advance(double dt)`, as Mesh).
  void advance(double dt) {
    (advance_type<Ws>(dt), ...);
  }

  /// Calls f(wall, id, material, enabled) for every wall in id order.
  template <class F>
  void for_each(F&& f) const {
    for (std::size_t g = 0; g < index_.size(); ++g) {
      const WallId id{static_cast<std::uint32_t>(g)};
      const_cast<WallSet*>(this)->visit(id, [&](auto& e) { f(e.wall, id, e.material, e.enabled); });
    }
  }

  void check(WallId id) const {
    if (to_underlying(id) >= index_.size())
      throw InputError("wall", detail::to_text(to_underlying(id)), "unknown wall id");
  }

 private:
  template <class W>
  struct Entry {
    W wall;
    std::uint32_t material;
    bool enabled;
  };

  template <class W>
  void advance_type(double dt) {
    if constexpr (MovingWall<W>)
      for (auto& e : std::get<std::vector<Entry<W>>>(walls_)) e.wall.advance(dt);
  }

  template <class W>
  static constexpr std::uint32_t type_index() {
    std::uint32_t i = 0, r = 0;
    ((std::is_same_v<W, Ws> ? (r = i, ++i) : ++i), ...);
    return r;
  }
  template <class F>
  void for_each_type(F&& f) const {
    (f.template operator()<Ws>(std::get<std::vector<Entry<Ws>>>(walls_)), ...);
  }
  template <class F>
  void visit(WallId id, F&& f) {
    check(id);
    const auto [type, local] = index_[to_underlying(id)];
    std::uint32_t t = 0;
    ((t++ == type ? (f(std::get<std::vector<Entry<Ws>>>(walls_)[local]), 0) : 0), ...);
  }

  std::tuple<std::vector<Entry<Ws>>...> walls_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> index_;
};

/// The analytic walls: what Simulation holds unless told otherwise. Triangle meshes (and the STL
/// reader they bring) are opt-in: `Simulation<Model, Integ, Search, MeshWalls>` with
/// <granule/geometry/mesh.hpp>.
using DefaultWalls = WallSet<Plane, Disk, Cylinder, ConeFrustum>;

}  // namespace granule
