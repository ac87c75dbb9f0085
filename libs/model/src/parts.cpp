#include "trackpick/model/parts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>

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
  for (const auto& piece : part.pieces)
    add_prism(m, piece_polygon(piece, cylinder_segments), piece_half_length(piece), piece);
  return m;
}

void compute_mass_properties(PartType& part) {
  double vol = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const auto& p : part.pieces) {
    double v = 0.0;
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
    }
    vol += v;
    moment += v * p.position;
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
  std::vector<double> coords;
  coords.reserve(mesh.vertices.size() * 3);
  for (const auto& v : mesh.vertices) {
    coords.push_back(v.x());
    coords.push_back(v.y());
    coords.push_back(v.z());
  }
  struct Facet {
    Eigen::Vector3d n;
    double offset;
    std::vector<Eigen::Vector3d> pts;
  };
  std::vector<Facet> facets;
  {
    qhT qh_qh;
    qhT* qh = &qh_qh;
    qh_zero(qh, stderr);
    char options[] = "qhull Qt";
    const int rc = qh_new_qhull(qh, 3, static_cast<int>(mesh.vertices.size()), coords.data(), False,
                                options, nullptr, stderr);
    if (rc != 0) {
      qh_freeqhull(qh, !qh_ALL);
      throw Error("convex hull of part '" + part.name + "' failed");
    }
    facetT* facet;
    vertexT *vertex, **vertexp;
    FORALLfacets {
      Eigen::Vector3d n(facet->normal[0], facet->normal[1], facet->normal[2]);
      Facet* target = nullptr;
      for (auto& f : facets)
        if (f.n.dot(n) > 1.0 - 1e-9 && std::abs(f.offset - facet->offset) < 1e-7) target = &f;
      if (!target) {
        facets.push_back({n, facet->offset, {}});
        target = &facets.back();
      }
      FOREACHvertex_(facet->vertices)
          target->pts.emplace_back(vertex->point[0], vertex->point[1], vertex->point[2]);
    }
    qh_freeqhull(qh, !qh_ALL);
    int curlong = 0, totlong = 0;
    qh_memfreeshort(qh, &curlong, &totlong);
  }
  std::vector<StablePose> out;
  const Eigen::Vector3d c = part.com;
  for (const auto& f : facets) {
    const Eigen::Vector3d e1 = f.n.unitOrthogonal();
    const Eigen::Vector3d e2 = f.n.cross(e1);
    std::vector<Eigen::Vector2d> p2;
    for (const auto& p : f.pts) p2.emplace_back(p.dot(e1), p.dot(e2));
    const auto h = hull2d(p2);
    if (h.size() < 3) continue;
    const Eigen::Vector2d cp(c.dot(e1), c.dot(e2));
    double margin = 1e9, area = 0.0;
    for (std::size_t i = 0; i < h.size(); ++i) {
      const Eigen::Vector2d a = h[i], b = h[(i + 1) % h.size()];
      const Eigen::Vector2d d = (b - a).normalized();
      const double signed_dist =
          d.x() * (cp.y() - a.y()) - d.y() * (cp.x() - a.x());  // >0 left of ccw edge = inside
      margin = std::min(margin, signed_dist);
      area += 0.5 * (a.x() * b.y() - b.x() * a.y());
    }
    if (margin < min_margin_m) continue;
    StablePose s;
    s.R_rest_part = Eigen::Quaterniond::FromTwoVectors(f.n, -Eigen::Vector3d::UnitZ());
    s.origin_height_m = -f.offset;
    s.com_height_m = -f.n.dot(c) - f.offset;
    s.support_area_m2 = std::abs(area);
    s.stability_margin_m = margin;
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

void write_parts(const std::vector<PartType>& parts, const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::string y =
      "# Generated by `trackpick sim parts` from libs/sim/src/parts.cpp -- do not edit by hand.\n"
      "# Three rigid industrial parts, 225-350 g (thesis §4.1), 20-155 mm (Table 4-4); material\n"
      "# assumed aluminium. Frames: part origin on the bottom face; stable poses from the convex\n"
      "# hull and the centre of mass (quasi-static); quat_wxyz is R_rest_part (rest frame z up).\n"
      "parts:\n";
  for (const auto& p : parts) {
    write_stl(part_mesh(p), (std::filesystem::path(dir) / p.mesh_file).string(),
              "trackpick part " + p.name + " [m]");
    y += fmt::format(
        "  - name: {}\n    mesh: {}\n    density_kg_m3: {:.1f}\n    mass_kg: {:.5f}\n    com_m: "
        "{}\n    extent_m: {}\n",
        p.name, p.mesh_file, p.density_kg_m3, p.mass_kg, vec(p.com), vec(p.extent));
    y += fmt::format("    rgb: [{:.3f}, {:.3f}, {:.3f}]\n    pieces:\n", p.rgb.x(), p.rgb.y(),
                     p.rgb.z());
    for (const auto& q : p.pieces)
      y += fmt::format("      - {{kind: {}, size_m: {}, position_m: {}, quat_wxyz: {}}}\n",
                       kind_name(q.kind), vec(q.size), vec(q.position), quat(q.rotation));
    y += "    stable_poses:\n";
    for (const auto& s : p.stable_poses)
      y += fmt::format(
          "      - {{quat_wxyz: {}, origin_height_m: {:.6f}, com_height_m: {:.6f}, "
          "support_area_m2: {:.7f}, margin_m: {:.5f}, class: {}}}\n",
          quat(s.R_rest_part), s.origin_height_m, s.com_height_m, s.support_area_m2,
          s.stability_margin_m, s.pose_class);
  }
  const auto path = (std::filesystem::path(dir) / "parts.yaml").string();
  std::ofstream out(path);
  if (!out) throw Error("cannot write " + path);
  out << y;
}

std::vector<PartType> load_parts(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "parts.yaml").string();
  const ConfigNode root = ConfigNode::load_file(path);
  root.allow_only({"parts"});
  std::vector<PartType> parts;
  for (const auto& n : root.at("parts").elements()) {
    n.allow_only({"name", "mesh", "density_kg_m3", "mass_kg", "com_m", "extent_m", "rgb", "pieces",
                  "stable_poses"});
    PartType p;
    p.name = n.get_string("name");
    p.mesh_file = n.get_string("mesh");
    if (!std::filesystem::exists(std::filesystem::path(dir) / p.mesh_file))
      n.at("mesh").fail("mesh file not found in " + dir);
    p.density_kg_m3 = n.get_double("density_kg_m3", 100.0, 20000.0);
    // §4.1: the parts weigh 225-350 g
    p.mass_kg = n.get_double("mass_kg", 0.225, 0.350);
    p.com = read_vec3(n.at("com_m"));
    p.extent = read_vec3(n.at("extent_m"));
    // Table 4-4: object size 20-155 mm
    for (int k = 0; k < 3; ++k)
      if (p.extent[k] < 0.0 || p.extent[k] > 0.155)
        n.at("extent_m").fail("each extent must be in [0, 0.155] m");
    const auto rgb = n.at("rgb").as_doubles(3);
    p.rgb = Eigen::Vector3f(static_cast<float>(rgb[0]), static_cast<float>(rgb[1]),
                            static_cast<float>(rgb[2]));
    for (const auto& q : n.at("pieces").elements()) {
      q.allow_only({"kind", "size_m", "position_m", "quat_wxyz"});
      PartPiece piece;
      const std::string k = q.at("kind").as_choice({"box", "cylinder", "hex_prism"});
      piece.kind = k == "box"        ? PartPiece::Kind::kBox
                   : k == "cylinder" ? PartPiece::Kind::kCylinder
                                     : PartPiece::Kind::kHexPrism;
      piece.size = read_vec3(q.at("size_m"));
      piece.position = read_vec3(q.at("position_m"));
      piece.rotation = read_quat(q.at("quat_wxyz"));
      p.pieces.push_back(piece);
    }
    for (const auto& s : n.at("stable_poses").elements()) {
      s.allow_only(
          {"quat_wxyz", "origin_height_m", "com_height_m", "support_area_m2", "margin_m", "class"});
      StablePose sp;
      sp.R_rest_part = read_quat(s.at("quat_wxyz"));
      sp.origin_height_m = s.get_double("origin_height_m", -0.2, 0.2);
      sp.com_height_m = s.get_double("com_height_m", 0.0, 0.2);
      sp.support_area_m2 = s.get_double("support_area_m2", 0.0, 0.1);
      sp.stability_margin_m = s.get_double("margin_m", 0.0, 0.2);
      sp.pose_class = static_cast<int>(s.get_int("class", 0, 1000));
      p.stable_poses.push_back(sp);
    }
    if (p.pieces.empty()) n.at("pieces").fail("a part needs at least one piece");
    if (p.stable_poses.empty()) n.at("stable_poses").fail("a part needs at least one stable pose");
    parts.push_back(std::move(p));
  }
  if (parts.empty()) root.at("parts").fail("no parts");
  return parts;
}

}  // namespace trackpick::model
