// Versioned binary model DB: magic, format version, payload size, payload, FNV-1a checksum.
#include <cstring>
#include <fstream>
#include <sstream>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/descriptors.hpp"
#include "trackpick/perception/model_db.hpp"

namespace trackpick::perception {

namespace {
constexpr char kMagic[8] = {'T', 'P', 'M', 'O', 'D', 'E', 'L', 'S'};

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void pod(const T& v) {
    buf_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void str(const std::string& s) {
    pod(static_cast<std::uint32_t>(s.size()));
    buf_.append(s);
  }
  void floats(const std::vector<float>& v) {
    pod(static_cast<std::uint32_t>(v.size()));
    buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
  }
  void pose(const Pose& T) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) pod(T.matrix()(r, c));
  }
  const std::string& data() const { return buf_; }

 private:
  std::string buf_;
};

class Reader {
 public:
  Reader(const std::string& data, const std::string& path) : data_(data), path_(path) {}
  template <typename T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(static_cast<void*>(&v), data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::uint32_t count(std::uint32_t max) {
    const auto n = pod<std::uint32_t>();
    if (n > max) fail("count " + std::to_string(n) + " exceeds " + std::to_string(max));
    return n;
  }
  std::string str() {
    const auto n = count(1u << 20);
    need(n);
    std::string s = data_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::vector<float> floats() {
    const auto n = count(1u << 24);
    need(static_cast<std::size_t>(n) * sizeof(float));
    std::vector<float> v(n);
    // (an empty list, e.g. a view without a roll histogram: memcpy to null is undefined)
    if (n > 0) std::memcpy(v.data(), data_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
    return v;
  }
  Pose pose() {
    Pose T = Pose::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) T.matrix()(r, c) = pod<double>();
    return T;
  }
  bool done() const { return pos_ == data_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path_ + ": corrupt model DB (" + what + " at byte " + std::to_string(pos_) + ")");
  }

 private:
  void need(std::size_t n) const {
    if (pos_ + n > data_.size()) fail("truncated");
  }
  const std::string& data_;
  std::string path_;
  std::size_t pos_ = 0;
};

void write_params(Writer& w, const DbParams& p) {
  w.pod(p.radius_m);
  w.pod(p.step_deg);
  w.pod(static_cast<std::uint8_t>(p.descriptor));
  w.pod(static_cast<std::uint8_t>(p.units));
  w.pod(p.voxel_m);
  w.pod(p.normal_radius_m);
  w.pod(p.camera.fx);
  w.pod(p.camera.fy);
  w.pod(p.camera.cx);
  w.pod(p.camera.cy);
  w.pod(static_cast<std::int32_t>(p.camera.width));
  w.pod(static_cast<std::int32_t>(p.camera.height));
}

DbParams read_params(Reader& r) {
  DbParams p;
  p.radius_m = r.pod<double>();
  p.step_deg = r.pod<double>();
  const auto d = r.pod<std::uint8_t>();
  if (d > 3) r.fail("descriptor id " + std::to_string(d));
  p.descriptor = static_cast<DescriptorType>(d);
  const auto u = r.pod<std::uint8_t>();
  if (u > 1) r.fail("units id " + std::to_string(u));
  p.units = static_cast<MeshUnits>(u);
  p.voxel_m = r.pod<double>();
  p.normal_radius_m = r.pod<double>();
  p.camera.fx = r.pod<double>();
  p.camera.fy = r.pod<double>();
  p.camera.cx = r.pod<double>();
  p.camera.cy = r.pod<double>();
  p.camera.width = r.pod<std::int32_t>();
  p.camera.height = r.pod<std::int32_t>();
  return p;
}
}  // namespace

void save_model_db(const std::string& path, const ModelDb& db) {
  Writer w;
  write_params(w, db.params);
  w.pod(db.realised_step_deg);
  w.pod(static_cast<std::uint32_t>(db.models.size()));
  for (const auto& m : db.models) {
    w.str(m.name);
    w.pod(static_cast<std::uint32_t>(m.mesh.vertices.size()));
    for (const auto& v : m.mesh.vertices) w.pod(v);
    w.pod(static_cast<std::uint32_t>(m.mesh.triangles.size()));
    for (const auto& t : m.mesh.triangles) w.pod(t);
    w.pod(m.mass.volume_m3);
    w.pod(m.mass.com);
    w.pod(m.mass.inertia);
    w.pod(static_cast<std::uint32_t>(m.stable_poses.size()));
    for (const auto& s : m.stable_poses) {
      w.pod(s.normal_part);
      w.pose(s.T_plane_part);
      w.pod(s.probability);
      w.pod(s.com_height_m);
    }
    w.pod(static_cast<std::uint32_t>(m.symmetry.discrete.size()));
    for (const auto& R : m.symmetry.discrete) w.pod(R);
    w.pod(static_cast<std::uint8_t>(m.symmetry.continuous));
    w.pod(m.symmetry.axis);
    w.pod(static_cast<std::uint32_t>(m.views.size()));
    for (const auto& v : m.views) {
      w.pose(v.T_camera_part);
      w.pod(v.centroid_camera);
      w.pod(static_cast<std::uint32_t>(v.descriptors.size()));
      for (const auto& d : v.descriptors) w.floats(d);
      w.floats(v.roll_histogram);
      w.pod(v.num_points);
    }
  }
  std::ofstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot write model DB");
  f.write(kMagic, sizeof(kMagic));
  const std::uint32_t version = ModelDb::kFormatVersion;
  f.write(reinterpret_cast<const char*>(&version), 4);
  const std::uint64_t size = w.data().size(), sum = fnv1a(w.data());
  f.write(reinterpret_cast<const char*>(&size), 8);
  f.write(w.data().data(), static_cast<std::streamsize>(size));
  f.write(reinterpret_cast<const char*>(&sum), 8);
  if (!f) throw Error(path + ": write failed");
}

ModelDb load_model_db(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot open model DB");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string all = ss.str();
  if (all.size() < 28 || std::memcmp(all.data(), kMagic, 8) != 0)
    throw Error(path + ": not a trackpick model DB (bad magic)");
  std::uint32_t version;
  std::memcpy(&version, all.data() + 8, 4);
  if (version != ModelDb::kFormatVersion) {
    throw Error(path + ": model DB format version " + std::to_string(version) +
                ", this build reads version " + std::to_string(ModelDb::kFormatVersion) +
                "; rebuild it with `trackpick build-db`");
  }
  std::uint64_t size;
  std::memcpy(&size, all.data() + 12, 8);
  if (size != all.size() - 28)
    throw Error(path + ": corrupt model DB (size field does not match the file; truncated?)");
  const std::string payload = all.substr(20, size);
  std::uint64_t sum;
  std::memcpy(&sum, all.data() + 20 + size, 8);
  if (sum != fnv1a(payload)) throw Error(path + ": corrupt model DB (checksum mismatch)");
  Reader r(payload, path);
  ModelDb db;
  db.params = read_params(r);
  db.realised_step_deg = r.pod<double>();
  const auto nm = r.count(10000);
  for (std::uint32_t i = 0; i < nm; ++i) {
    ModelEntry m;
    m.name = r.str();
    const auto nv = r.count(1u << 26);
    m.mesh.vertices.resize(nv);
    for (auto& v : m.mesh.vertices) v = r.pod<Eigen::Vector3f>();
    const auto nt = r.count(1u << 26);
    m.mesh.triangles.resize(nt);
    for (auto& t : m.mesh.triangles) {
      t = r.pod<Eigen::Vector3i>();
      if (t.minCoeff() < 0 || t.maxCoeff() >= static_cast<int>(nv))
        r.fail("triangle index out of range");
    }
    m.mass.volume_m3 = r.pod<double>();
    m.mass.com = r.pod<Eigen::Vector3d>();
    m.mass.inertia = r.pod<Eigen::Matrix3d>();
    const auto ns = r.count(100000);
    for (std::uint32_t s = 0; s < ns; ++s) {
      StablePose sp;
      sp.normal_part = r.pod<Eigen::Vector3d>();
      sp.T_plane_part = r.pose();
      sp.probability = r.pod<double>();
      sp.com_height_m = r.pod<double>();
      m.stable_poses.push_back(sp);
    }
    const auto nd = r.count(1000);
    for (std::uint32_t s = 0; s < nd; ++s) m.symmetry.discrete.push_back(r.pod<Eigen::Matrix3d>());
    m.symmetry.continuous = r.pod<std::uint8_t>() != 0;
    m.symmetry.axis = r.pod<Eigen::Vector3d>();
    const auto nviews = r.count(100000);
    for (std::uint32_t v = 0; v < nviews; ++v) {
      ModelView view;
      view.T_camera_part = r.pose();
      view.centroid_camera = r.pod<Eigen::Vector3f>();
      const auto ndesc = r.count(1000);
      for (std::uint32_t d = 0; d < ndesc; ++d) view.descriptors.push_back(r.floats());
      view.roll_histogram = r.floats();
      view.num_points = r.pod<std::uint32_t>();
      if (!view.roll_histogram.empty() &&
          view.roll_histogram.size() != static_cast<std::size_t>(2 * kRollBins)) {
        r.fail("roll histogram size");
      }
      m.views.push_back(std::move(view));
    }
    db.models.push_back(std::move(m));
  }
  if (!r.done()) r.fail("trailing bytes");
  return db;
}

std::string describe_param_mismatch(const DbParams& a, const DbParams& b) {
  std::ostringstream os;
  const auto cmp = [&](const char* name, auto x, auto y) {
    if (x != y) os << (os.tellp() > 0 ? ", " : "") << name << " " << x << " vs " << y;
  };
  cmp("radius_m", a.radius_m, b.radius_m);
  cmp("step_deg", a.step_deg, b.step_deg);
  cmp("descriptor", std::string(descriptor_name(a.descriptor)),
      std::string(descriptor_name(b.descriptor)));
  cmp("units", std::string(units_name(a.units)), std::string(units_name(b.units)));
  cmp("voxel_m", a.voxel_m, b.voxel_m);
  cmp("normal_radius_m", a.normal_radius_m, b.normal_radius_m);
  cmp("camera.fx", a.camera.fx, b.camera.fx);
  cmp("camera.fy", a.camera.fy, b.camera.fy);
  cmp("camera.cx", a.camera.cx, b.camera.cx);
  cmp("camera.cy", a.camera.cy, b.camera.cy);
  cmp("camera.width", a.camera.width, b.camera.width);
  cmp("camera.height", a.camera.height, b.camera.height);
  return os.str();
}

ModelDb load_model_db(const std::string& path, const DbParams& expected) {
  ModelDb db = load_model_db(path);
  const std::string diff = describe_param_mismatch(db.params, expected);
  if (!diff.empty())
    throw Error(path + ": model DB was built with other parameters (DB vs requested: " + diff +
                ")");
  return db;
}

}  // namespace trackpick::perception
