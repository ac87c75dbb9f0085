#include "trackpick/model/parts.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <unordered_map>

#include <fmt/format.h>
#include <unistd.h>
#include <Eigen/Eigenvalues>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace trackpick::model {
namespace {

constexpr double kPi = 3.14159265358979323846;
// aluminium 6061 [kg/m^3]: the thesis names no material, parts are assumed machined aluminium
constexpr double kAluminium = 2700.0;

PartPiece box(const Eigen::Vector3d& half, const Eigen::Vector3d& pos) {
  PartPiece p;
  p.kind = PartPiece::Kind::kBox;
  p.size = half;
  p.position = pos;
  return p;
}

PartPiece cylinder(double r, double half_len, const Eigen::Vector3d& pos,
                   PartPiece::Kind kind = PartPiece::Kind::kCylinder,
                   const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  PartPiece p;
  p.kind = kind;
  p.size = Eigen::Vector3d(r, half_len, 0.0);
  p.position = pos;
  p.rotation = q;
  return p;
}

// polygon prism (ccw polygon in piece xy, half length h along piece z) appended to mesh
void add_prism(TriMesh& m, const std::vector<Eigen::Vector2d>& poly, double h,
               const PartPiece& piece) {
  const int n = static_cast<int>(poly.size());
  const int base = static_cast<int>(m.vertices.size());
  auto tf = [&](double x, double y, double z) -> Eigen::Vector3f {
    const Eigen::Vector3d v = piece.position + piece.rotation * Eigen::Vector3d(x, y, z);
    return v.cast<float>();
  };
  for (const auto& p : poly) m.vertices.push_back(tf(p.x(), p.y(), -h));
  for (const auto& p : poly) m.vertices.push_back(tf(p.x(), p.y(), h));
  const int cb = static_cast<int>(m.vertices.size());
  m.vertices.push_back(tf(0, 0, -h));
  m.vertices.push_back(tf(0, 0, h));
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    // sides (outward normals for a ccw polygon)
    m.triangles.emplace_back(base + i, base + j, base + n + j);
    m.triangles.emplace_back(base + i, base + n + j, base + n + i);
    // bottom (normal -z) and top (normal +z)
    m.triangles.emplace_back(cb, base + j, base + i);
    m.triangles.emplace_back(cb + 1, base + n + i, base + n + j);
  }
}

std::vector<Eigen::Vector2d> piece_polygon(const PartPiece& p, int segments) {
  std::vector<Eigen::Vector2d> poly;
  switch (p.kind) {
    case PartPiece::Kind::kBox:
      poly = {{-p.size.x(), -p.size.y()},
              {p.size.x(), -p.size.y()},
              {p.size.x(), p.size.y()},
              {-p.size.x(), p.size.y()}};
      break;
    case PartPiece::Kind::kCylinder:
      for (int i = 0; i < segments; ++i) {
        const double a = 2.0 * kPi * i / segments;
        poly.emplace_back(p.size.x() * std::cos(a), p.size.x() * std::sin(a));
      }
      break;
    case PartPiece::Kind::kHexPrism: {
      const double rc = p.size.x() / std::cos(kPi / 6.0);  // circumradius from across-flats/2
      for (int i = 0; i < 6; ++i) {
        const double a = kPi / 6.0 + kPi / 3.0 * i;
        poly.emplace_back(rc * std::cos(a), rc * std::sin(a));
      }
      break;
    }
    case PartPiece::Kind::kMesh:
      break;  // not a prism (hull_mesh)
  }
  return poly;
}

double piece_half_length(const PartPiece& p) {
  return p.kind == PartPiece::Kind::kBox ? p.size.z() : p.size.y();
}

// 2-D convex hull (monotone chain), ccw
std::vector<Eigen::Vector2d> hull2d(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (pts.size() < 3) return pts;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 1e-14) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i - 1]) <= 1e-14) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// The facets of the convex hull of `pts` (qhull, triangulated "Qt"): outward unit normal, offset
// (n.x + offset = 0 on the plane) and the point indices of each triangle.
struct HullFacet {
  Eigen::Vector3d n;
  double offset = 0.0;
  std::array<int, 3> ids{};
};

std::vector<HullFacet> convex_hull(const std::vector<Eigen::Vector3d>& pts,
                                   const std::string& what) {
  if (pts.size() < 4) throw Error("convex hull of " + what + ": fewer than 4 points");
  std::vector<double> coords;
  coords.reserve(pts.size() * 3);
  for (const auto& v : pts) {
    coords.push_back(v.x());
    coords.push_back(v.y());
    coords.push_back(v.z());
  }
  std::vector<HullFacet> out;
  qhT qh_qh;
  qhT* qh = &qh_qh;
  qh_zero(qh, stderr);
  char options[] = "qhull Qt";
  const int rc = qh_new_qhull(qh, 3, static_cast<int>(pts.size()), coords.data(), False, options,
                              nullptr, stderr);
  if (rc == 0) {
    facetT* facet;
    vertexT *vertex, **vertexp;
    FORALLfacets {
      HullFacet f;
      f.n = Eigen::Vector3d(facet->normal[0], facet->normal[1], facet->normal[2]);
      f.offset = facet->offset;
      int k = 0;
      FOREACHvertex_(facet->vertices) {
        if (k < 3) f.ids[static_cast<std::size_t>(k)] = qh_pointid(qh, vertex->point);
        ++k;
      }
      if (k != 3) continue;
      // orient the triangle with the outward normal
      const Eigen::Vector3d a = pts[static_cast<std::size_t>(f.ids[0])],
                            b = pts[static_cast<std::size_t>(f.ids[1])],
                            c = pts[static_cast<std::size_t>(f.ids[2])];
      if ((b - a).cross(c - a).dot(f.n) < 0) std::swap(f.ids[1], f.ids[2]);
      out.push_back(f);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (rc != 0 || out.size() < 4)
    throw Error("convex hull of " + what + " failed (flat or degenerate point set)");
  return out;
}

// the hull of a mesh piece as a triangle mesh, in the part frame
void add_hull(TriMesh& m, const PartPiece& piece) {
  std::vector<Eigen::Vector3d> pts;
  for (const auto& v : piece.vertices) pts.push_back(piece.position + piece.rotation * v);
  const auto facets = convex_hull(pts, "a mesh piece");
  std::map<int, int> index;
  for (const auto& f : facets) {
    Eigen::Vector3i t;
    for (int k = 0; k < 3; ++k) {
      const int id = f.ids[static_cast<std::size_t>(k)];
      auto it = index.find(id);
      if (it == index.end()) {
        it = index.emplace(id, static_cast<int>(m.vertices.size())).first;
        m.vertices.push_back(pts[static_cast<std::size_t>(id)].cast<float>());
      }
      t[k] = it->second;
    }
    m.triangles.push_back(t);
  }
}

// solid angle of the triangle (a, b, c) seen from the origin (Van Oosterom & Strackee 1983)
double solid_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = std::abs(a.dot(b.cross(c)));
  const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return 2.0 * std::atan2(num, den);
}

std::string vec(const Eigen::Vector3d& v) {
  return fmt::format("[{:.6f}, {:.6f}, {:.6f}]", v.x(), v.y(), v.z());
}
std::string quat(const Eigen::Quaterniond& q) {
  return fmt::format("[{:.9f}, {:.9f}, {:.9f}, {:.9f}]", q.w(), q.x(), q.y(), q.z());
}

const char* kind_name(PartPiece::Kind k) {
  switch (k) {
    case PartPiece::Kind::kBox:
      return "box";
    case PartPiece::Kind::kCylinder:
      return "cylinder";
    case PartPiece::Kind::kHexPrism:
      return "hex_prism";
    case PartPiece::Kind::kMesh:
      return "mesh";
  }
  return "?";
}

Eigen::Vector3d read_vec3(const ConfigNode& n) {
  const auto v = n.as_doubles(3);
  return {v[0], v[1], v[2]};
}
Eigen::Quaterniond read_quat(const ConfigNode& n) {
  const auto v = n.as_doubles(4);
  Eigen::Quaterniond q(v[0], v[1], v[2], v[3]);
  if (std::abs(q.norm() - 1.0) > 1e-6) n.fail("quaternion must have unit norm");
  return q.normalized();
}

}  // namespace

std::vector<PartType> design_parts() {
  std::vector<PartType> parts;
  // 1. L-bracket: base plate 90x60x12 mm with an upright plate 12x60x58 mm on one end.
  {
    PartType p;
    p.name = "bracket";
    p.density_kg_m3 = kAluminium;
    p.rgb = {0.85f, 0.25f, 0.15f};
    p.pieces.push_back(box({0.045, 0.030, 0.006}, {0.0, 0.0, 0.006}));
    p.pieces.push_back(box({0.006, 0.030, 0.029}, {-0.039, 0.0, 0.012 + 0.029}));
    parts.push_back(p);
  }
  // 2. flanged hub: flange d84 x 10 mm with a hub d44 x 45 mm on top.
  {
    PartType p;
    p.name = "hub";
    p.density_kg_m3 = kAluminium;
    p.rgb = {0.20f, 0.45f, 0.90f};
    p.pieces.push_back(cylinder(0.042, 0.005, {0.0, 0.0, 0.005}));
    p.pieces.push_back(cylinder(0.022, 0.0225, {0.0, 0.0, 0.010 + 0.0225}));
    parts.push_back(p);
  }
  // 3. hexagon bar: 36 mm across flats, 80 mm long, lying along x.
  {
    PartType p;
    p.name = "hexbar";
    p.density_kg_m3 = kAluminium;
    p.rgb = {0.95f, 0.80f, 0.15f};
    // axis along part x; one flat down (the prism's flat normals are at 0, 60, ... deg)
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()));
    p.pieces.push_back(cylinder(0.018, 0.040, {0.0, 0.0, 0.018}, PartPiece::Kind::kHexPrism, q));
    parts.push_back(p);
  }
  for (auto& p : parts) {
    p.mesh_file = p.name + ".stl";
    compute_mass_properties(p);
    p.stable_poses = compute_stable_poses(p);
  }
  return parts;
}

TriMesh part_mesh(const PartType& part, int cylinder_segments) {
  TriMesh m;
  for (const auto& piece : part.pieces) {
    if (piece.kind == PartPiece::Kind::kMesh)
      add_hull(m, piece);
    else
      add_prism(m, piece_polygon(piece, cylinder_segments), piece_half_length(piece), piece);
  }
  return m;
}

bool has_mesh_pieces(const PartType& part) {
  for (const auto& p : part.pieces)
    if (p.kind == PartPiece::Kind::kMesh) return true;
  return false;
}

void compute_mass_properties(PartType& part) {
  double vol = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const auto& p : part.pieces) {
    double v = 0.0;
    Eigen::Vector3d c = p.position;
    switch (p.kind) {
      case PartPiece::Kind::kBox:
        v = 8.0 * p.size.x() * p.size.y() * p.size.z();
        break;
      case PartPiece::Kind::kCylinder:
        v = kPi * p.size.x() * p.size.x() * 2.0 * p.size.y();
        break;
      case PartPiece::Kind::kHexPrism:
        v = 2.0 * std::sqrt(3.0) * p.size.x() * p.size.x() * 2.0 * p.size.y();
        break;
      case PartPiece::Kind::kMesh: {
        TriMesh hull;
        add_hull(hull, p);
        const MeshMass mm = mesh_mass_properties(hull);
        v = mm.volume_m3;
        c = mm.com;
        break;
      }
    }
    vol += v;
    moment += v * c;
  }
  const TriMesh m = part_mesh(part, 64);
  for (const auto& v : m.vertices) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  part.mass_kg = vol * part.density_kg_m3;
  part.com = moment / vol;
  part.extent = hi - lo;
}

std::vector<StablePose> compute_stable_poses(const PartType& part, double min_margin_m) {
  const TriMesh mesh = part_mesh(part, 64);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) pts.push_back(v.cast<double>());
  return compute_stable_poses(pts, part.com, "part '" + part.name + "'", min_margin_m);
}

std::vector<StablePose> compute_stable_poses(const std::vector<Eigen::Vector3d>& points,
                                             const Eigen::Vector3d& com, const std::string& what,
                                             double min_margin_m) {
  // the hull's triangles merged into its planar faces
  struct Face {
    Eigen::Vector3d n;
    double offset;
    std::vector<int> ids;          // every point id on the face
    std::vector<int> ring;         // the face polygon, ccw about n
    std::vector<double> edge_out;  // signed distance of the COM projection to edge i (>0 inside)
    double margin = 0.0, area = 0.0, solid_angle = 0.0;
  };
  std::vector<Face> faces;
  for (const HullFacet& t : convex_hull(points, what)) {
    Face* target = nullptr;
    for (auto& f : faces)
      if (f.n.dot(t.n) > 1.0 - 1e-9 && std::abs(f.offset - t.offset) < 1e-7) target = &f;
    if (!target) {
      faces.push_back({t.n, t.offset, {}, {}, {}});
      target = &faces.back();
    }
    for (int id : t.ids) target->ids.push_back(id);
    // solid angle of the triangle seen from the COM: the directions of fall it catches
    target->solid_angle += solid_angle(points[static_cast<std::size_t>(t.ids[0])] - com,
                                       points[static_cast<std::size_t>(t.ids[1])] - com,
                                       points[static_cast<std::size_t>(t.ids[2])] - com);
  }
  const Eigen::Vector3d c = com;
  for (auto& f : faces) {
    std::sort(f.ids.begin(), f.ids.end());
    f.ids.erase(std::unique(f.ids.begin(), f.ids.end()), f.ids.end());
    const Eigen::Vector3d e1 = f.n.unitOrthogonal();
    const Eigen::Vector3d e2 = f.n.cross(e1);
    std::vector<Eigen::Vector2d> p2;
    for (int id : f.ids) {
      const Eigen::Vector3d& p = points[static_cast<std::size_t>(id)];
      p2.emplace_back(p.dot(e1), p.dot(e2));
    }
    const auto h = hull2d(p2);
    if (h.size() < 3) {
      f.margin = -1e9;
      continue;
    }
    for (const auto& q : h) {  // the ids of the polygon's corners
      for (std::size_t k = 0; k < p2.size(); ++k)
        if ((p2[k] - q).squaredNorm() < 1e-24) {
          f.ring.push_back(f.ids[k]);
          break;
        }
    }
    const Eigen::Vector2d cp(c.dot(e1), c.dot(e2));
    double margin = 1e9, area = 0.0;
    for (std::size_t i = 0; i < h.size(); ++i) {
      const Eigen::Vector2d a = h[i], b = h[(i + 1) % h.size()];
      const Eigen::Vector2d d = (b - a).normalized();
      const double signed_dist =
          d.x() * (cp.y() - a.y()) - d.y() * (cp.x() - a.x());  // >0 left of ccw edge = inside
      f.edge_out.push_back(signed_dist);
      margin = std::min(margin, signed_dist);
      area += 0.5 * (a.x() * b.y() - b.x() * a.y());
    }
    f.margin = margin;
    f.area = std::abs(area);
  }
  // drop probability, quasi-static: a part falling with gravity along -n first touches the face
  // its COM ray pierces; a face without the COM over it tips over the edge the COM projection
  // lies furthest beyond, onto the neighbouring face, until a stable face holds it
  const auto stable = [&](const Face& f) { return f.margin >= min_margin_m; };
  std::vector<double> caught(faces.size(), 0.0);
  double total = 0.0;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    std::size_t at = i;
    for (int step = 0; step < 64 && !stable(faces[at]); ++step) {
      const Face& f = faces[at];
      if (f.ring.size() < 3) break;
      std::size_t worst = 0;
      for (std::size_t e = 1; e < f.edge_out.size(); ++e)
        if (f.edge_out[e] < f.edge_out[worst]) worst = e;
      const int a = f.ring[worst], b = f.ring[(worst + 1) % f.ring.size()];
      std::size_t next = at;
      for (std::size_t k = 0; k < faces.size(); ++k) {
        if (k == at) continue;
        const auto& ids = faces[k].ids;
        if (std::binary_search(ids.begin(), ids.end(), a) &&
            std::binary_search(ids.begin(), ids.end(), b))
          next = k;
      }
      if (next == at) break;
      at = next;
    }
    if (!stable(faces[at])) continue;  // a cycle of marginal faces: left out, the rest scaled
    caught[at] += faces[i].solid_angle;
    total += faces[i].solid_angle;
  }
  std::vector<StablePose> out;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const Face& f = faces[i];
    if (!stable(f)) continue;
    StablePose s;
    s.R_rest_part = Eigen::Quaterniond::FromTwoVectors(f.n, -Eigen::Vector3d::UnitZ());
    s.origin_height_m = -f.offset;
    s.com_height_m = -f.n.dot(c) - f.offset;
    s.support_area_m2 = f.area;
    s.stability_margin_m = f.margin;
    s.drop_probability = total > 0 ? caught[i] / total : 0.0;
    out.push_back(s);
  }
  std::sort(out.begin(), out.end(), [](const StablePose& a, const StablePose& b) {
    if (std::abs(a.com_height_m - b.com_height_m) > 1e-9) return a.com_height_m < b.com_height_m;
    return a.support_area_m2 > b.support_area_m2;
  });
  // poses equal up to symmetry: same COM height and support area
  std::vector<std::pair<double, double>> classes;
  for (auto& s : out) {
    int id = -1;
    for (std::size_t k = 0; k < classes.size(); ++k)
      if (std::abs(classes[k].first - s.com_height_m) < 5e-4 &&
          std::abs(classes[k].second - s.support_area_m2) < 1e-5 + 0.02 * s.support_area_m2)
        id = static_cast<int>(k);
    if (id < 0) {
      id = static_cast<int>(classes.size());
      classes.emplace_back(s.com_height_m, s.support_area_m2);
    }
    s.pose_class = id;
  }
  return out;
}

TriMesh weld_vertices(const TriMesh& mesh, double weld_m) {
  TriMesh out;
  std::map<std::array<long long, 3>, int> index;
  std::vector<int> remap(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d v = mesh.vertices[i].cast<double>();
    const std::array<long long, 3> key{std::llround(v.x() / weld_m), std::llround(v.y() / weld_m),
                                       std::llround(v.z() / weld_m)};
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, static_cast<int>(out.vertices.size())).first;
      out.vertices.push_back(mesh.vertices[i]);
    }
    remap[i] = it->second;
  }
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3i r(remap[static_cast<std::size_t>(t[0])],
                            remap[static_cast<std::size_t>(t[1])],
                            remap[static_cast<std::size_t>(t[2])]);
    if (r[0] == r[1] || r[1] == r[2] || r[0] == r[2]) continue;
    out.triangles.push_back(r);
  }
  return out;
}

void check_closed_mesh(const TriMesh& input, const std::string& what, double weld_m) {
  const TriMesh mesh = weld_vertices(input, weld_m);
  if (mesh.triangles.size() < 4) throw Error(what + ": not a solid (fewer than 4 triangles)");
  const int n = static_cast<int>(mesh.vertices.size());
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= n) throw Error(what + ": a triangle names a missing vertex");
  // every edge of a closed, consistently oriented 2-manifold is used by two triangles, once
  // in each direction
  std::map<std::pair<int, int>, std::pair<int, int>> edges;  // (lo, hi) -> uses lo->hi, hi->lo
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      (a < b ? e.first : e.second) += 1;
    }
  std::size_t open = 0, non_manifold = 0, flipped = 0;
  int open_at = -1, non_manifold_at = -1, flipped_at = -1;
  for (const auto& [e, uses] : edges) {
    const int total = uses.first + uses.second;
    if (total == 1) {
      ++open;
      if (open_at < 0) open_at = e.first;
    } else if (total > 2) {
      ++non_manifold;
      if (non_manifold_at < 0) non_manifold_at = e.first;
    } else if (uses.first != 1) {
      ++flipped;
      if (flipped_at < 0) flipped_at = e.first;
    }
  }
  auto at = [&](int v) {
    const Eigen::Vector3f p = mesh.vertices[static_cast<std::size_t>(v)] * 1000.0f;
    return fmt::format("({:.2f}, {:.2f}, {:.2f}) mm", p.x(), p.y(), p.z());
  };
  if (open > 0)
    throw Error(fmt::format(
        "{}: open mesh: {} boundary edges belong to only one triangle (e.g. at {}); a part "
        "needs a closed (watertight) surface for its volume and mass",
        what, open, at(open_at)));
  if (non_manifold > 0)
    throw Error(fmt::format(
        "{}: non-manifold mesh: {} edges are shared by more than two triangles (e.g. at {}); "
        "export the part as one closed solid",
        what, non_manifold, at(non_manifold_at)));
  if (flipped > 0)
    throw Error(fmt::format(
        "{}: inconsistently oriented mesh: {} edges run the same way in both of their triangles "
        "(e.g. at {}); mend the normals in the CAD tool",
        what, flipped, at(flipped_at)));
}

MeshMass mesh_mass_properties(const TriMesh& mesh) {
  // each triangle with the origin spans a signed tetrahedron; its volume, first and second
  // moments sum to the solid's (divergence theorem)
  double vol = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // integral of x x^T dV
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    const double det = a.dot(b.cross(c));  // 6 x the tetrahedron's signed volume
    vol += det / 6.0;
    first += det / 24.0 * (a + b + c);
    // over a tetrahedron (0, a, b, c): integral x x^T = det/120 (sum_i v_i v_i^T + s s^T),
    // s = a + b + c
    const Eigen::Vector3d s = a + b + c;
    second += det / 120.0 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  MeshMass m;
  if (vol < 0) {  // inward normals
    vol = -vol;
    first = -first;
    second = -second;
  }
  m.volume_m3 = vol;
  if (vol <= 0) return m;
  m.com = first / vol;
  const Eigen::Matrix3d C = second - vol * m.com * m.com.transpose();  // about the COM
  m.inertia_per_density = Eigen::Matrix3d::Identity() * C.trace() - C;
  return m;
}

void write_stl(const TriMesh& mesh, const std::string& path, const std::string& header) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error("cannot write STL file " + path);
  char head[80] = {};
  std::strncpy(head, header.c_str(), sizeof(head) - 1);
  out.write(head, 80);
  const std::uint32_t n = static_cast<std::uint32_t>(mesh.triangles.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.vertices[static_cast<std::size_t>(t[0])],
                          b = mesh.vertices[static_cast<std::size_t>(t[1])],
                          c = mesh.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3f nrm = (b - a).cross(c - a).normalized();
    float buf[12] = {nrm.x(), nrm.y(), nrm.z(), a.x(), a.y(), a.z(),
                     b.x(),   b.y(),   b.z(),   c.x(), c.y(), c.z()};
    out.write(reinterpret_cast<const char*>(buf), sizeof(buf));
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
  if (!out) throw Error("failed writing STL file " + path);
}

TriMesh read_stl(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open STL file " + path);
  char head[80];
  std::uint32_t n = 0;
  in.read(head, 80);
  in.read(reinterpret_cast<char*>(&n), 4);
  const auto size = std::filesystem::file_size(path);
  if (!in || size != 84u + 50ull * n) throw Error("not a binary STL file (size mismatch): " + path);
  TriMesh m;
  for (std::uint32_t i = 0; i < n; ++i) {
    float buf[12];
    std::uint16_t attr;
    in.read(reinterpret_cast<char*>(buf), sizeof(buf));
    in.read(reinterpret_cast<char*>(&attr), 2);
    const int b = static_cast<int>(m.vertices.size());
    for (int k = 0; k < 3; ++k)
      m.vertices.emplace_back(buf[3 + 3 * k], buf[4 + 3 * k], buf[5 + 3 * k]);
    m.triangles.emplace_back(b, b + 1, b + 2);
  }
  return m;
}

std::string part_yaml_entry(const PartType& p) {
  std::string y = fmt::format(
      "  - name: {}\n    mesh: {}\n    density_kg_m3: {:.1f}\n    mass_kg: {:.5f}\n    com_m: "
      "{}\n    extent_m: {}\n",
      p.name, p.mesh_file, p.density_kg_m3, p.mass_kg, vec(p.com), vec(p.extent));
  if (!p.inertia.isZero(0.0)) {
    const Eigen::Matrix3d& I = p.inertia;
    y += fmt::format("    inertia_kgm2: [{:.6e}, {:.6e}, {:.6e}, {:.6e}, {:.6e}, {:.6e}]\n",
                     I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
  }
  if (p.symmetry_order != 1) y += fmt::format("    symmetry_order: {}\n", p.symmetry_order);
  y += fmt::format("    rgb: [{:.3f}, {:.3f}, {:.3f}]\n    pieces:\n", p.rgb.x(), p.rgb.y(),
                   p.rgb.z());
  for (const auto& q : p.pieces) {
    if (q.kind == PartPiece::Kind::kMesh) {
      y += "      - {kind: mesh, vertices_m: [";
      for (std::size_t i = 0; i < q.vertices.size(); ++i) {
        const Eigen::Vector3d v = q.position + q.rotation * q.vertices[i];
        y += fmt::format("{}{:.6f}, {:.6f}, {:.6f}", i ? ", " : "", v.x(), v.y(), v.z());
      }
      y += "]}\n";
      continue;
    }
    y += fmt::format("      - {{kind: {}, size_m: {}, position_m: {}, quat_wxyz: {}}}\n",
                     kind_name(q.kind), vec(q.size), vec(q.position), quat(q.rotation));
  }
  y += "    stable_poses:\n";
  for (const auto& s : p.stable_poses)
    y += fmt::format(
        "      - {{quat_wxyz: {}, origin_height_m: {:.6f}, com_height_m: {:.6f}, "
        "support_area_m2: {:.7f}, margin_m: {:.5f}, class: {}, drop_probability: {:.4f}}}\n",
        quat(s.R_rest_part), s.origin_height_m, s.com_height_m, s.support_area_m2,
        s.stability_margin_m, s.pose_class, s.drop_probability);
  return y;
}

void write_parts(const std::vector<PartType>& parts, const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::string y =
      "# The part types of the cell. `trackpick parts add FILE` adds a part from its mesh (STL, "
      "PLY,\n"
      "# OBJ); `trackpick sim parts` rewrites the three built-in thesis parts (225-350 g, thesis "
      "§4.1;\n"
      "# 20-155 mm, Table 4-4; aluminium assumed) and keeps the others. Frames: part origin on "
      "the\n"
      "# bottom face; stable poses from the convex hull and the centre of mass (quasi-static), "
      "with\n"
      "# the probability of each under a random drop; quat_wxyz is R_rest_part (rest frame z "
      "up).\n"
      "# Format: docs/configuration.md.\n"
      "parts:\n";
  for (const auto& p : parts) {
    if (!has_mesh_pieces(p))
      write_stl(part_mesh(p), (std::filesystem::path(dir) / p.mesh_file).string(),
                "trackpick part " + p.name + " [m]");
    y += part_yaml_entry(p);
  }
  const auto path = (std::filesystem::path(dir) / "parts.yaml").string();
  std::ofstream out(path);
  if (!out) throw Error("cannot write " + path);
  out << y;
  if (!out) throw Error("failed writing " + path);
}

std::vector<PartType> load_parts(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "parts.yaml").string();
  const ConfigNode root = ConfigNode::load_file(path);
  root.allow_only({"parts"});
  std::vector<PartType> parts;
  for (const auto& n : root.at("parts").elements()) {
    n.allow_only({"name", "mesh", "density_kg_m3", "mass_kg", "com_m", "extent_m", "inertia_kgm2",
                  "symmetry_order", "rgb", "pieces", "stable_poses"});
    PartType p;
    p.name = n.get_string("name");
    if (p.name.empty()) n.at("name").fail("must not be empty");
    for (const auto& q : parts)
      if (q.name == p.name) n.at("name").fail("duplicate part name '" + p.name + "'");
    p.mesh_file = n.get_string("mesh");
    if (!std::filesystem::exists(std::filesystem::path(dir) / p.mesh_file))
      n.at("mesh").fail("mesh file not found in " + dir);
    p.density_kg_m3 = n.get_double("density_kg_m3", 100.0, 20000.0);
    // physical sanity only: what the gripper and the arm can hold is check_part_fits()'s
    p.mass_kg = n.get_double("mass_kg", 0.001, 50.0);
    p.com = read_vec3(n.at("com_m"));
    p.extent = read_vec3(n.at("extent_m"));
    for (int k = 0; k < 3; ++k)
      if (!(p.extent[k] >= 0.0 && p.extent[k] <= 1.0))
        n.at("extent_m").fail("each extent must be in [0, 1] m");
    if (n.has("inertia_kgm2")) {
      const auto v = n.at("inertia_kgm2").as_doubles(6);
      Eigen::Matrix3d I;
      I << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
      const Eigen::Vector3d ev = es.eigenvalues();
      if (!I.allFinite() || ev.minCoeff() <= 0.0 || ev[0] + ev[1] < ev[2] * (1.0 - 1e-6))
        n.at("inertia_kgm2")
            .fail(
                "not a physical inertia (positive definite, triangle inequality of the principal "
                "moments)");
      p.inertia = I;
    }
    p.symmetry_order = static_cast<int>(n.get_int("symmetry_order", 0, 1000, 1));
    const auto rgb = n.at("rgb").as_doubles(3);
    p.rgb = Eigen::Vector3f(static_cast<float>(rgb[0]), static_cast<float>(rgb[1]),
                            static_cast<float>(rgb[2]));
    for (const auto& q : n.at("pieces").elements()) {
      PartPiece piece;
      const std::string k = q.at("kind").as_choice({"box", "cylinder", "hex_prism", "mesh"});
      if (k == "mesh") {
        q.allow_only({"kind", "vertices_m"});
        piece.kind = PartPiece::Kind::kMesh;
        const auto v = q.at("vertices_m").as_doubles();
        if (v.size() % 3 != 0 || v.size() < 12 || v.size() > 3 * 4096)
          q.at("vertices_m").fail("needs 4 to 4096 points as x, y, z triples");
        for (std::size_t i = 0; i < v.size(); i += 3) {
          const Eigen::Vector3d x(v[i], v[i + 1], v[i + 2]);
          if (!x.allFinite() || x.cwiseAbs().maxCoeff() > 1.0)
            q.at("vertices_m").fail("coordinates must be in [-1, 1] m");
          piece.vertices.push_back(x);
        }
        try {
          TriMesh hull;
          add_hull(hull, piece);
        } catch (const Error& e) {
          q.at("vertices_m").fail(e.what());
        }
        p.pieces.push_back(piece);
        continue;
      }
      q.allow_only({"kind", "size_m", "position_m", "quat_wxyz"});
      piece.kind = k == "box"        ? PartPiece::Kind::kBox
                   : k == "cylinder" ? PartPiece::Kind::kCylinder
                                     : PartPiece::Kind::kHexPrism;
      piece.size = read_vec3(q.at("size_m"));
      piece.position = read_vec3(q.at("position_m"));
      piece.rotation = read_quat(q.at("quat_wxyz"));
      p.pieces.push_back(piece);
    }
    for (const auto& s : n.at("stable_poses").elements()) {
      s.allow_only({"quat_wxyz", "origin_height_m", "com_height_m", "support_area_m2", "margin_m",
                    "class", "drop_probability"});
      StablePose sp;
      sp.R_rest_part = read_quat(s.at("quat_wxyz"));
      sp.origin_height_m = s.get_double("origin_height_m", -1.0, 1.0);
      sp.com_height_m = s.get_double("com_height_m", 0.0, 1.0);
      sp.support_area_m2 = s.get_double("support_area_m2", 0.0, 1.0);
      sp.stability_margin_m = s.get_double("margin_m", 0.0, 1.0);
      sp.pose_class = static_cast<int>(s.get_int("class", 0, 1000));
      sp.drop_probability = s.get_double("drop_probability", 0.0, 1.0, 0.0);
      p.stable_poses.push_back(sp);
    }
    if (p.pieces.empty()) n.at("pieces").fail("a part needs at least one piece");
    if (p.stable_poses.empty()) n.at("stable_poses").fail("a part needs at least one stable pose");
    parts.push_back(std::move(p));
  }
  if (parts.empty()) root.at("parts").fail("no parts");
  return parts;
}

void add_part(const std::string& dir, const PartType& part, const TriMesh& mesh,
              const StoreFault& fault) {
  namespace fs = std::filesystem;
  const fs::path yaml = fs::path(dir) / "parts.yaml";
  const fs::path stl = fs::path(dir) / part.mesh_file;
  for (const auto& p : load_parts(dir))
    if (p.name == part.name)
      throw Error("parts: " + yaml.string() + " already has a part named '" + part.name + "'");
  if (fs::exists(stl)) throw Error("parts: " + stl.string() + " exists already");
  std::string text;
  {
    std::ifstream in(yaml);
    if (!in) throw Error("cannot read " + yaml.string());
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string before = text;
  if (!text.empty() && text.back() != '\n') text += '\n';
  text += part_yaml_entry(part);
  const std::string tag = ".tmp-" + std::to_string(::getpid());
  const fs::path stl_tmp = stl.string() + tag, yaml_tmp = yaml.string() + tag;
  const fs::path yaml_old = yaml.string() + ".old" + tag;
  std::error_code ec;
  bool mesh_placed = false, yaml_placed = false;
  try {
    write_stl(mesh, stl_tmp.string(), "trackpick part " + part.name + " [m]");
    {
      std::ofstream out(yaml_tmp);
      out << text;
      out.flush();
      if (!out) throw Error("failed writing " + yaml_tmp.string());
    }
    if (fault) fault("mesh written");
    fs::rename(stl_tmp, stl);
    mesh_placed = true;
    if (fault) fault("mesh in place");
    fs::copy_file(yaml, yaml_old, fs::copy_options::overwrite_existing);
    fs::rename(yaml_tmp, yaml);
    yaml_placed = true;
    if (fault) fault("parts file in place");
    load_parts(dir);  // what a later command reads must load
    fs::remove(yaml_old, ec);
  } catch (...) {
    if (yaml_placed) {
      fs::rename(yaml_old, yaml, ec);
      if (ec) std::ofstream(yaml) << before;
    }
    if (mesh_placed) fs::remove(stl, ec);
    fs::remove(stl_tmp, ec);
    fs::remove(yaml_tmp, ec);
    fs::remove(yaml_old, ec);
    throw;
  }
}

}  // namespace trackpick::model
