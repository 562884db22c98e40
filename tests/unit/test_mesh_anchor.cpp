// SPDX-License-Identifier: MIT
// The LIGGGHTS reference case's STL funnel and plug (examples/hall_flow/data/geom/, from the LIGGGHTS 3.8 hall-small reference case) against the analytic
// ConeFrustum + Cylinder + Disk of the same geometry (hall-small/README.md): same contacts
// for sample spheres on the cone, the cylinder, the concave cone-cylinder junction, the orifice
// rim and the plug.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

using namespace granule;

namespace {

// the hall-small LIGGGHTS reference case's STL files, shipped with the Hall example (examples/hall_flow/data/geom)
const std::string geom = std::string(GRANULE_TEST_DATA_DIR) + "/geom/";
constexpr double R_orifice = 0.0045, R_top = 0.014, H_cone = 0.016454482671904337,
                 H_cyl = 0.008, R_plug = 0.0055;
constexpr double alpha = 30.0 * pi / 180.0;
constexpr double facet = 2 * pi / 72;  // the STL's 72 segments, vertices at azimuth k * 5 deg

struct Found {
  std::vector<WallContact> analytic, mesh;
};

Found probe(const std::vector<Mesh>& meshes, const Vec3& c, double r) {
  const ConeFrustum cone{{0, 0, 0}, {0, 0, 1}, R_orifice, R_top, alpha};
  const Cylinder cyl{{0, 0, H_cone}, {0, 0, 1}, R_top, H_cyl};
  const Disk plug{{0, 0, 0}, {0, 0, 1}, R_plug};
  Found f;
  auto a = [&](const WallContact& k) { f.analytic.push_back(k); };
  cone.for_each_contact(c, r, a);
  cyl.for_each_contact(c, r, a);
  plug.for_each_contact(c, r, a);
  for (const Mesh& m : meshes) m.for_each_contact(c, r, [&](const WallContact& k) { f.mesh.push_back(k); });
  return f;
}

// Same contacts: equal count; each analytic contact has a mesh contact whose normal is within
// half a facet angle (2.5 deg, the largest tilt of a chord facet against the surface normal)
// plus 0.5 deg (rim edges: the chord rim lies up to the sag off the circle, seen from ~r), and
// whose overlap differs by at most the chord sag rho (1 - cos(2.5 deg)) at the contact radius
// (the inscribed 72-gon lies inside the circle by at most that) plus 1e-12 m.
void check_same(const Found& f, const Vec3& c) {
  INFO("centre " << c.transpose());
  REQUIRE(f.mesh.size() == f.analytic.size());
  for (const WallContact& a : f.analytic) {
    const WallContact* best = &f.mesh[0];
    for (const WallContact& m : f.mesh)
      if (m.normal.dot(a.normal) > best->normal.dot(a.normal)) best = &m;
    const double angle = std::acos(std::clamp(best->normal.dot(a.normal), -1.0, 1.0));
    const double rho = std::hypot(a.point.x(), a.point.y());
    CHECK(angle <= 0.5 * facet + 0.5 * pi / 180);
    CHECK(std::abs(best->overlap - a.overlap) <= rho * (1 - std::cos(0.5 * facet)) + 1e-12);
  }
}

}  // namespace

TEST_CASE("the reference funnel.stl + plug.stl give the analytic cone/cylinder/disk contacts") {
  REQUIRE(std::filesystem::exists(geom + "funnel.stl"));
  const std::vector<Mesh> meshes = {Mesh::from_stl(geom + "funnel.stl"), Mesh::from_stl(geom + "plug.stl")};
  // 3 patches: the outside, the inner cone and the inner cylinder (concave 30 deg junction)
  CHECK(meshes[0].patch_count() == 3);
  CHECK(meshes[0].edge_stats().convex + meshes[0].edge_stats().concave == 72);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const Vec3 cone_in(-std::cos(alpha), 0, std::sin(alpha));  // inward normal in the x-z meridian
  int samples = 0;
  for (int k = 0; k < 400; ++k) {
    const double r = 0.0003 + 0.0007 * u01(rng);
    const double delta = 0.1 * r * u01(rng);
    const double phi = 2 * pi * u01(rng);
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(phi, Vec3::UnitZ()).toRotationMatrix();
    Vec3 c;
    switch (k % 5) {
      case 0: {  // on the cone wall
        const double zs = (1.5 * r) + (H_cone - 3 * r) * u01(rng);
        c = rot * (Vec3(R_orifice + zs * std::tan(alpha), 0, zs) + (r - delta) * cone_in);
        break;
      }
      case 1: {  // on the cylinder wall
        const double zs = H_cone + 1.5 * r + (H_cyl - 3 * r) * u01(rng);
        c = rot * Vec3(R_top - (r - delta), 0, zs);
        break;
      }
      case 2: {  // in the concave junction, touching both
        const Vec3 bis = (cone_in + Vec3(-1, 0, 0)).normalized();
        const double d = (r - delta) / std::cos(0.5 * alpha);  // the walls meet at alpha
        c = rot * (Vec3(R_top, 0, H_cone) + d * bis);
        break;
      }
      case 3: {  // under the orifice rim, touching its edge
        const double th = (10 + 70 * u01(rng)) * pi / 180;  // below the horizontal, inwards
        c = rot * (Vec3(R_orifice, 0, 0) + (r - delta) * Vec3(-std::cos(th), 0, -std::sin(th)));
        break;
      }
      default: {  // on the plug, inside the orifice or against the cone
        const double rho = (R_orifice + 0.2 * r) * std::sqrt(u01(rng));
        c = rot * Vec3(rho, 0, r - delta);
      }
    }
    const Found f = probe(meshes, c, r);
    if (f.analytic.empty()) continue;
    ++samples;
    check_same(f, c);
  }
  CHECK(samples > 350);
  // plug: flat, so exactly the analytic disk contact (mesh feet computed as the plane does)
  for (int k = 0; k < 50; ++k) {
    const double r = 0.0005;
    const Vec3 c(0.004 * (u01(rng) - 0.5), 0.004 * (u01(rng) - 0.5), 0.9 * r);
    const Found f = probe({meshes[1]}, c, r);
    REQUIRE(f.mesh.size() == 1);
    REQUIRE(f.analytic.size() == 1);
    CHECK(std::abs(f.mesh[0].overlap - f.analytic[0].overlap) < 1e-18);
    CHECK((f.mesh[0].normal - f.analytic[0].normal).norm() < 1e-15);
  }
}
