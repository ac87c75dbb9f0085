#include "trackpick/perception/mesh.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "trackpick/common/error.hpp"

namespace trackpick::perception {

MeshUnits parse_units(const std::string& text) {
  if (text == "mm") return MeshUnits::millimetres;
  if (text == "m") return MeshUnits::metres;
  throw Error("units: '" + text + "' is not one of mm, m");
}

const char* units_name(MeshUnits u) { return u == MeshUnits::millimetres ? "mm" : "m"; }

static double unit_scale(MeshUnits u) { return u == MeshUnits::millimetres ? 1e-3 : 1.0; }

namespace {
// The guard in front of assimp 5.2's PLY reader, which never returns on a header without
// "end_header" (it reads the file again and again: tests/fuzz/regression/mesh/assimp_hang.bin,
// 152 bytes; the same without a sanitizer). The header must be the PLY grammar, end with
// "end_header" within 64 kB, and its element counts must fit the bytes after it (each element
// takes at least one byte in every PLY encoding), so no count makes assimp allocate or loop
// beyond the file.
void check_ply_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // assimp names the unreadable file
  in.seekg(0, std::ios::end);
  const auto file_size = static_cast<std::uint64_t>(std::max<std::streamoff>(in.tellg(), 0));
  in.seekg(0);
  constexpr std::size_t kMaxHeader = 64 * 1024;
  std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(file_size, kMaxHeader)), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  auto refuse = [&](std::size_t line, const std::string& why) {
    throw Error(path + ": not a PLY mesh (header line " + std::to_string(line) + ": " + why + ")");
  };
  static const char* const kTypes[] = {"char",  "uchar",  "short",   "ushort", "int",   "uint",
                                       "float", "double", "int8",    "uint8",  "int16", "uint16",
                                       "int32", "uint32", "float32", "float64"};
  auto is_type = [](const std::string& t) {
    return std::any_of(std::begin(kTypes), std::end(kTypes), [&](const char* k) { return t == k; });
  };
  std::size_t pos = 0, line_no = 0;
  std::uint64_t entries = 0;
  bool in_element = false;
  while (true) {
    const std::size_t end = head.find('\n', pos);
    if (end == std::string::npos) refuse(line_no + 1, "no end_header within 64 kB");
    std::string line = head.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string w;
    words >> w;
    if (line_no == 1) {
      if (line != "ply") refuse(1, "the first line is not 'ply'");
      continue;
    }
    if (line_no == 2) {
      std::string format, version;
      words >> format >> version;
      if (w != "format" ||
          (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian"))
        refuse(2, "expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      continue;
    }
    if (w == "comment" || w == "obj_info") continue;
    if (w == "end_header") break;
    if (w == "element") {
      std::string name, count, extra;
      words >> name >> count >> extra;
      if (name.empty() || count.empty() || !extra.empty() ||
          count.find_first_not_of("0123456789") != std::string::npos || count.size() > 12)
        refuse(line_no, "expected 'element <name> <count>'");
      entries += std::stoull(count);
      in_element = true;
      continue;
    }
    if (w == "property") {
      if (!in_element) refuse(line_no, "a property before any element");
      std::string a, b, c, extra;
      words >> a >> b >> c >> extra;
      const bool scalar = is_type(a) && !b.empty() && c.empty();
      const bool list = a == "list" && is_type(b) && is_type(c) && !extra.empty();
      std::string more;
      if ((!scalar && !list) || (words >> more))
        refuse(line_no,
               "expected 'property <type> <name>'"
               " or 'property list <type> <type> <name>'");
      continue;
    }
    refuse(line_no, "unknown keyword '" + w + "' (data before end_header?)");
  }
  if (entries > file_size - pos)
    throw Error(path + ": not a PLY mesh (its header declares " + std::to_string(entries) +
                " elements, more than the " + std::to_string(file_size - pos) +
                " bytes after it can hold)");
}

std::string lower_extension(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}
}  // namespace

TriangleMesh load_mesh(const std::string& path, MeshUnits units) {
  Assimp::Importer importer;
  // assimp picks its reader by the extension; for one it does not know it tries every reader's
  // signature test, which could hand the file to the PLY reader past the guard below
  const std::string ext = lower_extension(path);
  if (ext.empty() || !importer.IsExtensionSupported(ext))
    throw Error(path + ": unknown mesh file type '" + ext + "' (STL, OBJ, PLY, ...)");
  if (ext == ".ply") check_ply_header(path);
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_PreTransformVertices | aiProcess_DropNormals);
  if (scene == nullptr) throw Error(path + ": cannot read mesh: " + importer.GetErrorString());
  TriangleMesh mesh;
  const float s = static_cast<float>(unit_scale(units));
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const int base = static_cast<int>(mesh.vertices.size());
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      const aiVector3D& v = am->mVertices[i];
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
        throw Error(path + ": vertex " + std::to_string(i) + " is not finite");
      }
      mesh.vertices.emplace_back(s * v.x, s * v.y, s * v.z);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      mesh.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                  base + static_cast<int>(face.mIndices[1]),
                                  base + static_cast<int>(face.mIndices[2]));
    }
  }
  if (mesh.triangles.empty()) throw Error(path + ": mesh has no triangles");
  // unit sanity: parts on a belt are between 5 mm and 2 m across
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double extent = (hi - lo).maxCoeff();
  if (extent > 2.0 || extent < 0.005) {
    throw Error(path + ": mesh is " + std::to_string(extent) + " m across with --units " +
                units_name(units) + "; wrong units? (expected 5 mm .. 2 m)");
  }
  return mesh;
}

void write_stl(const std::string& path, const TriangleMesh& mesh, MeshUnits units) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot write");
  char header[80] = {};
  std::strncpy(header, "trackpick binary STL", sizeof(header) - 1);
  f.write(header, 80);
  const auto n = static_cast<std::uint32_t>(mesh.triangles.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  const float s = static_cast<float>(1.0 / unit_scale(units));
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.vertices[static_cast<std::size_t>(t[0])],
                          b = mesh.vertices[static_cast<std::size_t>(t[1])],
                          c = mesh.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3f nrm = (b - a).cross(c - a).normalized();
    float rec[12] = {nrm.x(),   nrm.y(),   nrm.z(),   s * a.x(), s * a.y(), s * a.z(),
                     s * b.x(), s * b.y(), s * b.z(), s * c.x(), s * c.y(), s * c.z()};
    f.write(reinterpret_cast<const char*>(rec), sizeof(rec));
    const std::uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
  if (!f) throw Error(path + ": write failed");
}

MassProperties mass_properties(const TriangleMesh& mesh) {
  // signed tetrahedra from the origin (exact for closed meshes)
  double vol = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // ∫ x xᵀ dV
  double area = 0;
  Eigen::Vector3d area_centroid = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d canon = (Eigen::Matrix3d() << 2, 1, 1, 1, 2, 1, 1, 1, 2).finished() / 120.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    Eigen::Matrix3d A;
    A << a, b, c;
    const double d = A.determinant();
    vol += d / 6.0;
    first += d / 24.0 * (a + b + c);
    second += d * A * canon * A.transpose();
    const double ar = 0.5 * (b - a).cross(c - a).norm();
    area += ar;
    area_centroid += ar * (a + b + c) / 3.0;
  }
  MassProperties mp;
  if (std::abs(vol) < 1e-12) {
    mp.com = area > 0 ? Eigen::Vector3d(area_centroid / area) : Eigen::Vector3d::Zero();
    return mp;
  }
  if (vol < 0) {  // inward-facing mesh: flip signs
    vol = -vol;
    first = -first;
    second = -second;
  }
  mp.volume_m3 = vol;
  mp.com = first / vol;
  const Eigen::Matrix3d C = second - vol * mp.com * mp.com.transpose();  // about the COM
  mp.inertia = Eigen::Matrix3d::Identity() * C.trace() - C;
  return mp;
}

void sample_surface(const TriangleMesh& mesh, double spacing_m, unsigned seed,
                    std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& normals) {
  points.clear();
  normals.clear();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double per_area = 1.0 / (spacing_m * spacing_m);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    if (area <= 0) continue;
    const double expected = area * per_area;
    auto n = static_cast<int>(expected);
    if (uni(rng) < expected - n) ++n;
    const Eigen::Vector3f nrm = cr.normalized().cast<float>();
    for (int i = 0; i < n; ++i) {
      double r1 = uni(rng), r2 = uni(rng);
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      points.push_back((a + r1 * (b - a) + r2 * (c - a)).cast<float>());
      normals.push_back(nrm);
    }
  }
}

TriangleMesh transformed(const TriangleMesh& mesh, const Pose& T) {
  TriangleMesh out = mesh;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f p = T.translation().cast<float>();
  for (auto& v : out.vertices) v = R * v + p;
  return out;
}

void append(TriangleMesh& a, const TriangleMesh& b) {
  const int base = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const auto& t : b.triangles) a.triangles.emplace_back(t.array() + base);
}

TriangleMesh make_box(double sx, double sy, double sz) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(static_cast<float>((i & 1 ? 0.5 : -0.5) * sx),
                            static_cast<float>((i & 2 ? 0.5 : -0.5) * sy),
                            static_cast<float>((i & 4 ? 0.5 : -0.5) * sz));
  }
  // outward-facing quads (counter-clockwise seen from outside)
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

TriangleMesh make_cylinder(double radius, double height, int segments) {
  TriangleMesh m;
  const auto h2 = static_cast<float>(height / 2);
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * std::numbers::pi * i / segments;
    const auto x = static_cast<float>(radius * std::cos(a)),
               y = static_cast<float>(radius * std::sin(a));
    m.vertices.emplace_back(x, y, -h2);
    m.vertices.emplace_back(x, y, h2);
  }
  const int bot = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0.f, 0.f, -h2);
  m.vertices.emplace_back(0.f, 0.f, h2);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.emplace_back(b0, b1, t1);
    m.triangles.emplace_back(b0, t1, t0);
    m.triangles.emplace_back(bot, b1, b0);
    m.triangles.emplace_back(bot + 1, t0, t1);
  }
  return m;
}

TriangleMesh make_l_bracket(double lx, double w, double hz, double t) {
  // base plate along x from 0..lx, upright at x in [0, t] up to hz; origin at the outer corner
  TriangleMesh base = transformed(make_box(lx, w, t), Pose(Eigen::Translation3d(lx / 2, 0, t / 2)));
  TriangleMesh up =
      transformed(make_box(t, w, hz - t), Pose(Eigen::Translation3d(t / 2, 0, t + (hz - t) / 2)));
  append(base, up);  // two touching closed boxes: volume and hull are those of the L
  return base;
}

std::vector<std::pair<std::string, TriangleMesh>> test_parts() {
  return {{"box", make_box(0.08, 0.05, 0.03)},
          {"l_bracket", make_l_bracket(0.09, 0.04, 0.06, 0.008)},
          {"cylinder", make_cylinder(0.025, 0.07, 48)}};
}

}  // namespace trackpick::perception
