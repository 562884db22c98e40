// SPDX-License-Identifier: MIT
#pragma once
// Material properties (per material) and contact properties (per material pair).
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace granule {

/// Bulk properties of one material. SI units.
struct Material {
  double young = 0.0;    ///< Young's modulus E [Pa]
  double poisson = 0.0;  ///< Poisson ratio nu [-], in (-1, 0.5)
  double density = 0.0;  ///< density rho [kg/m^3]
};

/// A named per-pair constant of a law beyond the stock three (PairProperties::set): a key of at
/// most 23 characters and its value.
struct PairValue {
  char key[24] = {};
  double value = 0.0;
};

/// Contact properties of one pair of materials: the stock laws' three (restitution, sliding,
/// rolling) and up to eight named constants of other laws (a user law's cohesion energy, a
/// bridge volume, ...), which its make_params reads with get() or get_or(). For example
///   sim.set_pair(a, b, PairProperties{.restitution = 0.5}.set("surface_energy", 0.1));
/// Plain numbers and characters (checkpoints store and compare them bytewise).
struct PairProperties {
  double restitution = 1.0;  ///< normal coefficient of restitution e [-], in (0, 1]
  double sliding = 0.0;      ///< Coulomb sliding friction mu_s [-], >= 0
  double rolling = 0.0;      ///< rolling friction mu_r [-], >= 0
  std::array<PairValue, 8> extra{};  ///< named constants, in the order set (empty keys unused)

  /// Sets the constant `key` (replacing its value if set). Throws InputError for an empty key,
  /// one longer than 23 characters, a ninth key or a non-finite value.
  PairProperties& set(std::string_view key, double value) {
    if (key.empty() || key.size() >= sizeof(PairValue::key))
      throw InputError("pair property", std::string(key), "a key needs 1 to 23 characters");
    if (!std::isfinite(value)) throw InputError(std::string(key), detail::to_text(value), "must be finite");
    for (PairValue& e : extra)
      if (e.key[0] == '\0' || key == e.key) {
        std::fill(std::begin(e.key), std::end(e.key), '\0');
        std::copy(key.begin(), key.end(), e.key);
        e.value = value;
        return *this;
      }
    throw InputError("pair property", std::string(key), "at most 8 named pair properties");
  }
  /// The constant `key`, if set.
  std::optional<double> find(std::string_view key) const {
    for (const PairValue& e : extra)
      if (e.key[0] != '\0' && key == e.key) return e.value;
    return std::nullopt;
  }
  /// The constant `key`; an InputError naming it when it was not set.
  double get(std::string_view key) const {
    if (const auto v = find(key)) return *v;
    throw InputError("pair property", std::string(key),
                     "not set for this material pair: set_pair(a, b, PairProperties{...}.set(key, value))");
  }
  double get_or(std::string_view key, double fallback) const { return find(key).value_or(fallback); }
};

/// What a law's `make_params` receives: both materials and their pair properties.
struct MaterialPair {
  Material a;
  Material b;
  PairProperties pair;
};

/// Checks a material; throws InputError naming the field.
inline void validate(const Material& m) {
  using detail::to_text;
  if (!(std::isfinite(m.young) && m.young > 0))
    throw InputError("young", to_text(m.young), "Young's modulus must be finite and > 0 [Pa]");
  if (!(std::isfinite(m.poisson) && m.poisson > -1.0 && m.poisson < 0.5))
    throw InputError("poisson", to_text(m.poisson), "Poisson ratio must lie in (-1, 0.5)");
  if (!(std::isfinite(m.density) && m.density > 0))
    throw InputError("density", to_text(m.density), "density must be finite and > 0 [kg/m^3]");
}

/// Checks pair properties; throws InputError naming the field.
inline void validate(const PairProperties& p) {
  using detail::to_text;
  if (!(std::isfinite(p.restitution) && p.restitution > 0.0 && p.restitution <= 1.0))
    throw InputError("restitution", to_text(p.restitution), "restitution must lie in (0, 1]");
  if (!(std::isfinite(p.sliding) && p.sliding >= 0.0))
    throw InputError("sliding", to_text(p.sliding), "sliding friction must be finite and >= 0");
  if (!(std::isfinite(p.rolling) && p.rolling >= 0.0))
    throw InputError("rolling", to_text(p.rolling), "rolling friction must be finite and >= 0");
  for (const PairValue& e : p.extra)  // (set() checks these; a hand-filled array is checked here)
    if (e.key[0] != '\0' && !std::isfinite(e.value)) throw InputError(e.key, to_text(e.value), "must be finite");
}

/// Materials and the symmetric table of pair properties (unset pairs stay empty).
class MaterialTable {
 public:
  MaterialId add(const Material& m) {
    validate(m);
    materials_.push_back(m);
    const std::size_t n = materials_.size();
    std::vector<std::optional<PairProperties>> grown(n * n);
    for (std::size_t i = 0; i + 1 < n; ++i)
      for (std::size_t j = 0; j + 1 < n; ++j) grown[i * n + j] = pairs_[i * (n - 1) + j];
    pairs_ = std::move(grown);
    return MaterialId{static_cast<std::uint32_t>(n - 1)};
  }

  void set_pair(MaterialId a, MaterialId b, const PairProperties& p) {
    check(a);
    check(b);
    validate(p);
    const std::size_t n = materials_.size(), i = to_underlying(a), j = to_underlying(b);
    pairs_[i * n + j] = p;
    pairs_[j * n + i] = p;
  }

  std::size_t size() const { return materials_.size(); }
  const Material& material(MaterialId m) const {
    check(m);
    return materials_[to_underlying(m)];
  }
  const std::optional<PairProperties>& pair(MaterialId a, MaterialId b) const {
    check(a);
    check(b);
    return pairs_[to_underlying(a) * materials_.size() + to_underlying(b)];
  }
  void check(MaterialId m) const {
    if (to_underlying(m) >= materials_.size())
      throw InputError("material", detail::to_text(to_underlying(m)), "unknown material id");
  }

 private:
  std::vector<Material> materials_;
  std::vector<std::optional<PairProperties>> pairs_;
};

}  // namespace granule
