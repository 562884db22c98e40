// SPDX-License-Identifier: MIT
#pragma once
// ParaView/VTK output in the VTK XML formats
// (https://vtk.org/wp-content/uploads/2015/04/file-formats.pdf):
//   write_particles_vtu   spheres as an UnstructuredGrid of vertex cells with point data
//                         radius, diameter, velocity, angular_velocity, force_magnitude, id
//   SurfaceMesh           triangulated walls (revolved segments, rectangles) -> PolyData .vtp
//   PvdCollection         a .pvd file listing snapshots with their times (one time series)
// Binary data go in a raw appended section (header_type UInt64, little endian), ascii optional.
// Every file is written atomically with checked writes (io/output_file.hpp): a write error throws
// Error naming the file and leaves the previous file in place.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <granule/core/error.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <granule/io/output_file.hpp>
#include <string>
#include <utility>
#include <vector>

namespace granule::io {

enum class VtkEncoding { binary, ascii };

namespace detail {

/// A data array to be written: doubles (Float64), 64-bit ints (Int64) or bytes (UInt8).
struct VtkArray {
  std::string name;
  int components = 1;
  std::vector<double> f64;
  std::vector<std::int64_t> i64;
  std::vector<std::uint8_t> u8;
  const char* type() const { return !f64.empty() ? "Float64" : !i64.empty() ? "Int64" : "UInt8"; }
  std::size_t bytes() const { return f64.size() * 8 + i64.size() * 8 + u8.size(); }
};

class VtkXmlWriter {
 public:
  VtkXmlWriter(const std::string& path, VtkEncoding enc) : f_(path), enc_(enc) {
    static_assert(std::endian::native == std::endian::little,
                  "the VTK writer assumes little endian");
  }
  VtkXmlWriter(const VtkXmlWriter&) = delete;
  VtkXmlWriter& operator=(const VtkXmlWriter&) = delete;

  void text(const std::string& s) { f_.write(s); }
  /// Writes the DataArray element (inline for ascii, a reference into the appended block else).
  void array(const VtkArray& a) {
    f_.printf("<DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" ", a.type(),
              a.name.c_str(), a.components);
    if (enc_ == VtkEncoding::binary) {
      f_.printf("format=\"appended\" offset=\"%llu\"/>\n",
                static_cast<unsigned long long>(offset_));
      offset_ += 8 + a.bytes();
      pending_.push_back(&a);
      return;
    }
    f_.write("format=\"ascii\">\n");
    for (double v : a.f64) f_.printf("%.10g ", v);
    for (auto v : a.i64) f_.printf("%lld ", static_cast<long long>(v));
    for (auto v : a.u8) f_.printf("%u ", static_cast<unsigned>(v));
    f_.write("\n</DataArray>\n");
  }
  /// Closes the XML (and writes the appended binary block), then commits the file atomically;
  /// throws Error naming the file on any write error.
  void finish(const char* dataset) {
    f_.printf("</%s>\n", dataset);
    if (enc_ == VtkEncoding::binary) {
      f_.write("<AppendedData encoding=\"raw\">\n_");
      for (const VtkArray* a : pending_) {
        const std::uint64_t nb = a->bytes();
        f_.write(&nb, 8);
        if (!a->f64.empty()) f_.write(a->f64.data(), 8 * a->f64.size());
        if (!a->i64.empty()) f_.write(a->i64.data(), 8 * a->i64.size());
        if (!a->u8.empty()) f_.write(a->u8.data(), a->u8.size());
      }
      f_.write("\n</AppendedData>\n");
    }
    f_.write("</VTKFile>\n");
    f_.commit();
  }

 private:
  OutputFile f_;  // atomic: a file not finished (an exception) is never left in place
  VtkEncoding enc_;
  std::uint64_t offset_ = 0;
  std::vector<const VtkArray*> pending_;
};

inline const char* vtk_header(const char* type) {
  static thread_local std::string s;
  s = std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"") + type +
      "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  return s.c_str();
}

}  // namespace detail

/// Writes the particles as a .vtu (vertex cells; point data radius, diameter, velocity,
/// angular_velocity, force_magnitude, id). Units SI.
inline void write_particles_vtu(const std::string& path, const ParticleStore& ps,
                                VtkEncoding enc = VtkEncoding::binary) {
  const std::size_t n = ps.size();
  using detail::VtkArray;
  VtkArray pts{"Points", 3, {}, {}, {}}, rad{"radius", 1, {}, {}, {}},
      dia{"diameter", 1, {}, {}, {}}, vel{"velocity", 3, {}, {}, {}},
      ang{"angular_velocity", 3, {}, {}, {}}, fm{"force_magnitude", 1, {}, {}, {}},
      ids{"id", 1, {}, {}, {}}, con{"connectivity", 1, {}, {}, {}}, off{"offsets", 1, {}, {}, {}},
      typ{"types", 1, {}, {}, {}};
  pts.f64.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      pts.f64.push_back(ps.position.col(k)[i]);
      vel.f64.push_back(ps.velocity.col(k)[i]);
      ang.f64.push_back(ps.angular_velocity.col(k)[i]);
    }
    rad.f64.push_back(ps.radius[i]);
    dia.f64.push_back(2 * ps.radius[i]);
    fm.f64.push_back(ps.force.get(i).norm());
    ids.i64.push_back(static_cast<std::int64_t>(ps.id[i]));
    con.i64.push_back(static_cast<std::int64_t>(i));
    off.i64.push_back(static_cast<std::int64_t>(i + 1));
    typ.u8.push_back(1);  // VTK_VERTEX
  }
  if (n == 0) {  // keep the arrays typed when empty
    ids.i64.clear(), con.i64.clear(), off.i64.clear();
  }
  detail::VtkXmlWriter w(path, enc);
  w.text(detail::vtk_header("UnstructuredGrid"));
  w.text("<UnstructuredGrid>\n<Piece NumberOfPoints=\"" + std::to_string(n) +
         "\" NumberOfCells=\"" + std::to_string(n) + "\">\n");
  w.text("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
  for (const VtkArray* a : {&rad, &dia, &vel, &ang, &fm, &ids}) w.array(*a);
  w.text("</PointData>\n<Points>\n");
  w.array(pts);
  w.text("</Points>\n<Cells>\n");
  for (const VtkArray* a : {&con, &off, &typ}) w.array(*a);
  w.text("</Cells>\n</Piece>\n");
  w.finish("UnstructuredGrid");
}

/// A triangulated surface with an integer `part` label per triangle.
struct SurfaceMesh {
  std::vector<Vec3> points;
  std::vector<std::array<std::int64_t, 3>> triangles;
  std::vector<std::int64_t> part;

  /// The surface swept by the segment (rho0, h0)-(rho1, h1) revolved about the axis through
  /// `origin` along unit `axis` (disks, cylinders, cone frusta), with `segments` facets.
  void add_revolved(const Vec3& origin, const Vec3& axis, double rho0, double h0, double rho1,
                    double h1, int segments, std::int64_t label) {
    const Vec3 a = axis.normalized();
    const Vec3 t = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    const Vec3 e1 = (t - t.dot(a) * a).normalized(), e2 = a.cross(e1);
    const auto base = static_cast<std::int64_t>(points.size());
    for (int k = 0; k < segments; ++k) {
      const double phi = 2 * pi * k / segments;
      const Vec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
      points.push_back(origin + h0 * a + rho0 * radial);
      points.push_back(origin + h1 * a + rho1 * radial);
    }
    for (int k = 0; k < segments; ++k) {
      const std::int64_t i0 = base + 2 * k, i1 = i0 + 1;
      const std::int64_t j0 = base + 2 * ((k + 1) % segments), j1 = j0 + 1;
      triangles.push_back({i0, j0, i1});
      triangles.push_back({i1, j0, j1});
      part.push_back(label);
      part.push_back(label);
    }
  }
  /// Axis-aligned horizontal rectangle at height z, centred on (cx, cy).
  void add_rectangle(double cx, double cy, double z, double half_x, double half_y,
                     std::int64_t label) {
    const auto b = static_cast<std::int64_t>(points.size());
    points.push_back({cx - half_x, cy - half_y, z});
    points.push_back({cx + half_x, cy - half_y, z});
    points.push_back({cx + half_x, cy + half_y, z});
    points.push_back({cx - half_x, cy + half_y, z});
    triangles.push_back({b, b + 1, b + 2});
    triangles.push_back({b, b + 2, b + 3});
    part.push_back(label);
    part.push_back(label);
  }
};

/// Writes a SurfaceMesh as PolyData (.vtp) with cell data `part`.
inline void write_surface_vtp(const std::string& path, const SurfaceMesh& m,
                              VtkEncoding enc = VtkEncoding::binary) {
  using detail::VtkArray;
  VtkArray pts{"Points", 3, {}, {}, {}}, con{"connectivity", 1, {}, {}, {}},
      off{"offsets", 1, {}, {}, {}}, part{"part", 1, {}, {}, {}};
  for (const Vec3& p : m.points) pts.f64.insert(pts.f64.end(), {p.x(), p.y(), p.z()});
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    for (auto v : m.triangles[t]) con.i64.push_back(v);
    off.i64.push_back(static_cast<std::int64_t>(3 * (t + 1)));
    part.i64.push_back(m.part[t]);
  }
  detail::VtkXmlWriter w(path, enc);
  w.text(detail::vtk_header("PolyData"));
  w.text("<PolyData>\n<Piece NumberOfPoints=\"" + std::to_string(m.points.size()) +
         "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
         std::to_string(m.triangles.size()) + "\">\n<CellData Scalars=\"part\">\n");
  w.array(part);
  w.text("</CellData>\n<Points>\n");
  w.array(pts);
  w.text("</Points>\n<Polys>\n");
  w.array(con);
  w.array(off);
  w.text("</Polys>\n</Piece>\n");
  w.finish("PolyData");
}

/// A ParaView collection (.pvd): datasets with their simulated times, written on each add so an
/// interrupted run still leaves a readable series.
class PvdCollection {
 public:
  PvdCollection() = default;
  explicit PvdCollection(std::string path) : path_(std::move(path)) {}
  /// `file` relative to the .pvd's folder; `part` separates datasets shown together.
  void add(double time, const std::string& file, int part = 0) {
    entries_.push_back({time, file, part});
    write();
  }
  /// Writes the collection file atomically; throws Error naming it on any write error.
  void write() const {
    OutputFile f(path_);
    f.write(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" "
        "byte_order=\"LittleEndian\">\n<Collection>\n");
    for (const auto& e : entries_)
      f.printf("<DataSet timestep=\"%.9g\" group=\"\" part=\"%d\" file=\"%s\"/>\n", e.time,
               e.part, e.file.c_str());
    f.write("</Collection>\n</VTKFile>\n");
    f.commit();
  }
  std::size_t size() const { return entries_.size(); }
  struct Entry {
    double time;
    std::string file;
    int part;
  };
  const std::vector<Entry>& entries() const { return entries_; }
  void restore(std::vector<Entry> e) { entries_ = std::move(e); }

 private:
  std::string path_;
  std::vector<Entry> entries_;
};

}  // namespace granule::io
