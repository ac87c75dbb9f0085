#include "trackpick/sim/world.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "gl_context.hpp"
#include "mjcf.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/common/seed.hpp"
#include "trackpick/sim/depth_model.hpp"

namespace trackpick::sim {
namespace {

constexpr int kNumCameras = 3;
constexpr int kEdgeQueue = 64;

constexpr std::uint64_t mix(std::uint64_t x) noexcept { return splitmix64(x); }

template <class T>
void fnv(std::uint64_t& h, const T* p, std::size_t n) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n * sizeof(T); ++i) h = (h ^ b[i]) * 0x100000001B3ull;
}

// MuJoCo's default error handler waits for a key press; ours throws (the library is built with
// unwind tables), so a GL or model problem becomes an Error naming it
void mujoco_error(const char* msg) { throw Error(std::string("MuJoCo error: ") + msg); }

int must_id(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw Error("generated MJCF lacks '" + name + "'");
  return id;
}

}  // namespace

struct World::Impl {
  model::CellConfig cfg;
  std::vector<model::PartType> types;
  std::optional<ArmDescription> arm;
  MjcfOutput mj;
  mjVFS* vfs = nullptr;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  std::int64_t steps = 0;
  std::int64_t dt_ns = 1'000'000;

  // arm / carrier
  std::vector<int> arm_qadr, arm_dadr, arm_act;
  Eigen::VectorXd arm_limit;
  int flange_body = -1, tool_site = -1, tool_body = -1;
  // external wrench at the tool point, world frame (force, torque)
  Eigen::Vector3d push_force = Eigen::Vector3d::Zero(), push_torque = Eigen::Vector3d::Zero();
  // belt
  int belt_qadr = -1, belt_dadr = -1, belt_act = -1;
  double belt_cmd = 0.0, travel = 0.0;
  // light sensor
  bool beam = false;
  double clear_since = -1.0;
  std::int64_t edge_stamp[kEdgeQueue] = {};
  bool edge_blocked[kEdgeQueue] = {};
  int edge_count = 0;
  // gripper
  int g_qadr[5] = {}, g_dadr[5] = {},
      g_act[5] = {};  // finger_a, spread_b, finger_b, spread_c, finger_c
  hal::GripperCommand gcmd;
  hal::GripperStatus gstat;
  double g_ramp[5] = {};
  bool g_locked[5] = {};      // finger stalled on an object and held by the linkage
  double g_lock_for[5] = {};  // the request the lock belongs to
  double g_lock_q[5] = {};    // where the finger stalled
  double activation_until = -1.0;
  // parts
  std::vector<PartState> parts;
  std::vector<int> part_body, part_qadr, part_dadr;
  std::vector<double> missed_since;
  std::vector<double> placed_since;
  std::vector<PlacementEvent> placements;
  WorldCounters counters;
  int spawn_limit = 0;
  bool spawner_on = true;
  double next_spawn = 0.0;
  std::mt19937_64 rng;
  std::vector<std::string> bag;
  std::size_t bag_pos = 0;
  // rendering
  std::unique_ptr<GlContext> gl;
  bool render_ready = false;
  mjvScene scn;
  mjvOption opt;
  mjrContext con;
  int cam_id[kNumCameras] = {-1, -1, -1};
  std::vector<std::array<float, 3>> tex_mean_rgb;  // per texture: mean texel colour [0, 1]
  std::vector<unsigned char> rgb_buf;
  std::vector<float> depth_buf;
  hal::DepthImage raw_tmp;
  bool streaming[kNumCameras] = {};
  std::int64_t next_tick[kNumCameras] = {};
  std::int64_t tick_ns[kNumCameras] = {};
  mutable std::mutex frame_mutex;
  hal::RgbdFrame kinect_frame;
  hal::RgbFrame webcam_frame;
  std::uint64_t seq[kNumCameras] = {};
  bool profiling = false;
  RenderProfile profile[kNumCameras];
  int last_warning_total = 0;
  // arm contacts: pairs (arm body, other) touching at the last step, and the episodes
  std::vector<std::int64_t> touching, touching_prev;
  std::vector<ArmContact> contact_log;
  std::vector<int> body_part;  // body id -> part slot (-1: not a part)
  // unplanned part contacts: pairs (arm geom, part body) touching within the last kPartContactGap
  // and when they last touched, the episodes
  std::vector<std::pair<std::int64_t, double>> part_touching;
  std::vector<PartContact> part_contact_log;
  int part_contacts = 0;
  const char* contact_label = "";
  int grasp_part = -1;          // the part a close request is (was) on
  double release_until = -1.0;  // the release grace after a close request ended [s]
  bool close_request = false;

  ~Impl() {
    if (render_ready) {
      mjv_freeScene(&scn);
      mjr_freeContext(&con);
    }
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
    if (vfs) {
      mj_deleteVFS(vfs);
      delete vfs;
    }
  }

  const model::CameraConfig& cam_cfg(CameraId id) const {
    return cfg.cameras[static_cast<std::size_t>(id)];
  }

  void build() {
    mj = build_mjcf(cfg, types, arm);
    vfs = new mjVFS;
    mj_defaultVFS(vfs);
    auto add_buffer = [&](const std::string& name, const std::string& bytes) {
      if (mj_makeEmptyFileVFS(vfs, name.c_str(), static_cast<int>(bytes.size())) != 0)
        throw Error("MuJoCo VFS: cannot add " + name);
      const int i = mj_findFileVFS(vfs, name.c_str());
      std::memcpy(vfs->filedata[i], bytes.data(), bytes.size());
    };
    add_buffer("cell.xml", mj.xml);
    for (const auto& f : mj.files) add_buffer(f.name, f.bytes);
    const std::string dir = (std::filesystem::path(cfg.data_dir) / cfg.parts_dir).string() + "/";
    // read the files ourselves: mj_addFileVFS of MuJoCo 2.2.2 fails on absolute directories
    for (const auto& f : mj.disk_meshes) {
      std::ifstream in(dir + f, std::ios::binary);
      if (!in) throw Error("cannot read part mesh " + dir + f + " (run `trackpick sim parts`)");
      std::ostringstream ss;
      ss << in.rdbuf();
      add_buffer(f, ss.str());
    }
    char err[1024] = {};
    m = mj_loadXML("cell.xml", vfs, err, sizeof(err));
    if (!m) throw Error(std::string("MuJoCo rejected the generated cell model: ") + err);
    d = mj_makeData(m);
    dt_ns = std::llround(m->opt.timestep * 1e9);

    belt_qadr = m->jnt_qposadr[must_id(m, mjOBJ_JOINT, "belt")];
    belt_dadr = m->jnt_dofadr[must_id(m, mjOBJ_JOINT, "belt")];
    belt_act = must_id(m, mjOBJ_ACTUATOR, "belt");
    std::vector<std::string> arm_names;
    if (arm)
      for (const auto& j : arm->joints) arm_names.push_back(j.name);
    else
      arm_names = {"carrier_x", "carrier_y", "carrier_z", "carrier_yaw"};
    arm_limit.resize(static_cast<Eigen::Index>(arm_names.size()));
    for (std::size_t i = 0; i < arm_names.size(); ++i) {
      const int j = must_id(m, mjOBJ_JOINT, arm_names[i]);
      arm_qadr.push_back(m->jnt_qposadr[j]);
      arm_dadr.push_back(m->jnt_dofadr[j]);
      const int a = must_id(m, mjOBJ_ACTUATOR, arm_names[i]);
      arm_act.push_back(a);
      arm_limit[static_cast<Eigen::Index>(i)] = m->actuator_ctrlrange[2 * a + 1];
    }
    flange_body = must_id(m, mjOBJ_BODY, "flange");
    tool_site = must_id(m, mjOBJ_SITE, "tool");
    tool_body = m->site_bodyid[tool_site];
    const char* gn[5] = {"finger_a", "spread_b", "finger_b", "spread_c", "finger_c"};
    for (int k = 0; k < 5; ++k) {
      const int j = must_id(m, mjOBJ_JOINT, gn[k]);
      g_qadr[k] = m->jnt_qposadr[j];
      g_dadr[k] = m->jnt_dofadr[j];
      g_act[k] = must_id(m, mjOBJ_ACTUATOR, gn[k]);
    }
    for (int s = 0; s < mj.pool_size; ++s) {
      const int b = must_id(m, mjOBJ_BODY, fmt::format("part{}", s));
      const int j = m->body_jntadr[b];
      part_body.push_back(b);
      part_qadr.push_back(m->jnt_qposadr[j]);
      part_dadr.push_back(m->jnt_dofadr[j]);
      PartState ps;
      ps.type = mj.pool_types[static_cast<std::size_t>(s)];
      parts.push_back(ps);
      missed_since.push_back(-1.0);
      placed_since.push_back(-1.0);
    }
    body_part.assign(static_cast<std::size_t>(m->nbody), -1);
    for (std::size_t s = 0; s < part_body.size(); ++s)
      body_part[static_cast<std::size_t>(part_body[s])] = static_cast<int>(s);
    touching.reserve(256);
    part_touching.reserve(256);
    part_contact_log.reserve(World::kPartContactLogCapacity);
    touching_prev.reserve(256);
    for (int c = 0; c < kNumCameras; ++c) {
      cam_id[c] = must_id(m, mjOBJ_CAMERA, cfg.cameras[static_cast<std::size_t>(c)].name);
      tick_ns[c] = std::llround(1e9 / cfg.cameras[static_cast<std::size_t>(c)].rate_hz);
    }
    // arm initial configuration
    if (arm) {
      const std::vector<double>& q0 = cfg.robot_initial_q.empty() ? arm->home : cfg.robot_initial_q;
      if (!q0.empty() && q0.size() != arm_qadr.size())
        throw ConfigError(cfg.source, "robot.initial_q_rad",
                          fmt::format("needs {} values", arm_qadr.size()));
      for (std::size_t i = 0; i < q0.size(); ++i) d->qpos[arm_qadr[i]] = q0[i];
    }
    // gripper starts open at the basic-mode spread
    d->qpos[g_qadr[1]] = d->qpos[g_qadr[3]] = cfg.gripper.basic_spread_m;
    g_ramp[1] = g_ramp[3] = cfg.gripper.basic_spread_m;
    belt_cmd = cfg.conveyor.start_running ? cfg.conveyor.initial_speed_mps : 0.0;
    rng.seed(mix(cfg.seed));
    spawner_on = cfg.spawner.enabled;
    next_spawn = cfg.spawner.first_at_s;
    spawn_limit = cfg.spawner.max_parts;
    placements.reserve(4096);
    mj_forward(m, d);
    gstat.mode = hal::GripperMode::kBasic;
  }

  void init_render() {
    int w = 0, h = 0;
    for (const auto& c : cfg.cameras) {
      w = std::max(w, c.width);
      h = std::max(h, c.height);
    }
    gl = GlContext::create(w, h);
    mjv_defaultScene(&scn);
    mjv_defaultOption(&opt);
    mjr_defaultContext(&con);
    mjv_makeScene(m, &scn, 4000);
    try {
      mjr_makeContext(m, &con, mjFONTSCALE_100);
    } catch (const Error& e) {
      throw Error(std::string(e.what()) + " (GL backend " + gl->backend() +
                  "; MuJoCo 2.2.2 loads GL through libGL, so use EGL)");
    }
    mjr_setBuffer(mjFB_OFFSCREEN, &con);
    if (con.currentBuffer != mjFB_OFFSCREEN || con.offWidth < w || con.offHeight < h)
      throw Error(fmt::format("offscreen buffer unavailable ({}x{}, backend {})", con.offWidth,
                              con.offHeight, gl->backend()));
    opt.geomgroup[3] = 0;  // part collision pieces are drawn by their CAD mesh instead
    scn.flags[mjRND_SHADOW] = cfg.shadows ? 1 : 0;
    scn.flags[mjRND_REFLECTION] = 0;
    scn.flags[mjRND_SKYBOX] = 0;
    tex_mean_rgb.assign(static_cast<std::size_t>(m->ntex), {1.f, 1.f, 1.f});
    for (int t = 0; t < m->ntex; ++t) {
      const std::size_t n =
          static_cast<std::size_t>(m->tex_width[t]) * static_cast<std::size_t>(m->tex_height[t]);
      if (n == 0) continue;
      const mjtByte* px = m->tex_rgb + m->tex_adr[t];
      double sum[3] = {0, 0, 0};
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) sum[k] += px[3 * i + static_cast<std::size_t>(k)];
      for (int k = 0; k < 3; ++k)
        tex_mean_rgb[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)] =
            static_cast<float>(sum[k] / (255.0 * static_cast<double>(n)));
    }
    rgb_buf.resize(static_cast<std::size_t>(w) * h * 3);
    depth_buf.resize(static_cast<std::size_t>(w) * h);
    const auto& kc = cam_cfg(CameraId::kKinect);
    kinect_frame.frame_id = "kinect";
    kinect_frame.rgb.resize(kc.width, kc.height);
    kinect_frame.depth.resize(kc.width, kc.height);
    raw_tmp.resize(kc.width, kc.height);
    const auto& wc = cam_cfg(CameraId::kWebcam);
    webcam_frame.frame_id = "webcam";
    webcam_frame.rgb.resize(wc.width, wc.height);
    render_ready = true;
  }

  hal::Intrinsics intrinsics(CameraId id) const {
    const auto& c = cam_cfg(id);
    hal::Intrinsics K;
    K.width = c.width;
    K.height = c.height;
    K.fy = 0.5 * c.height / std::tan(0.5 * c.fovy_deg * M_PI / 180.0);
    K.fx = K.fy;  // MuJoCo renders square pixels
    K.cx = 0.5 * (c.width - 1);
    K.cy = 0.5 * (c.height - 1);
    return K;
  }

  // wall and process CPU time since the last lap [ms], only while profiling
  struct Lap {
    bool on;
    std::int64_t t = on ? monotonic_ns() : 0;
    std::int64_t c = on ? process_cpu_ns() : 0;
    static std::int64_t process_cpu_ns() noexcept {
      timespec ts{};
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
      return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
    }
    void add(RenderPhase& sum) noexcept {
      if (!on) return;
      const std::int64_t now = monotonic_ns(), cpu = process_cpu_ns();
      sum.wall_ms += 1e-6 * static_cast<double>(now - t);
      sum.cpu_ms += 1e-6 * static_cast<double>(cpu - c);
      t = now;
      c = cpu;
    }
  };

  // mjr_render draws the opaque geoms in scene order, and the floor plane is the model's first
  // geom: every pixel it covers was textured, then mostly drawn over by the belt, the arm and the
  // parts. Drawn last, the depth test rejects its hidden fragments before they are textured. The
  // image is the same (an opaque pixel keeps the nearest fragment whatever the order; only exact
  // depth ties can differ: none in the Kinect and webcam frames compared, one pixel of the
  // 1280x720 overview where something stands on the floor).
  void draw_planes_last() noexcept {
    int end = scn.ngeom;
    for (int i = end - 1; i >= 0; --i) {
      if (scn.geoms[i].type != mjGEOM_PLANE) continue;
      std::rotate(scn.geoms + i, scn.geoms + i + 1, scn.geoms + end);
      --end;
    }
  }

  // A textured plane drawn untextured in its texture's mean colour
  // (model::CameraConfig::floor_texture). Fixed-function lighting clamps the lit colour to 1 before
  // the texture modulates it, but an untextured colour is multiplied first: with the cell's lights
  // summing to L > 1 on the floor, the colour is divided by L so the plain floor has the brightness
  // of the texels' mean.
  void untextured_planes() noexcept {
    for (int i = 0; i < scn.ngeom; ++i) {
      mjvGeom& g = scn.geoms[i];
      if (g.type != mjGEOM_PLANE || g.texid < 0 || g.texid >= m->ntex) continue;
      const float n[3] = {g.mat[2], g.mat[5], g.mat[8]};  // the plane's normal (its z axis)
      float L = 0.f;
      for (int l = 0; l < scn.nlight; ++l) {
        const mjvLight& li = scn.lights[l];
        if (!li.directional) continue;
        // mjr_render points the headlight along the camera's view
        const float* dir = li.headlight ? scn.camera[0].forward : li.dir;
        const float cosine = -(n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2]);
        L += li.ambient[0] + li.diffuse[0] * std::max(0.f, cosine);
      }
      const float gain = L > 1.f ? 1.f / L : 1.f;
      const auto& mean = tex_mean_rgb[static_cast<std::size_t>(g.texid)];
      for (int k = 0; k < 3; ++k) g.rgba[k] *= mean[static_cast<std::size_t>(k)] * gain;
      g.texid = -1;
    }
  }

  void render(CameraId id, hal::RgbImage* rgb, hal::DepthImage* raw, hal::DepthImage* sensor,
              std::uint64_t noise_seed) {
    if (!render_ready) throw Error("rendering was not enabled for this world");
    RenderProfile& prof = profile[static_cast<int>(id)];
    Lap lap{profiling};
    gl->make_current();
    const auto& c = cam_cfg(id);
    const int w = c.width, h = c.height;
    mjvCamera cam;
    mjv_defaultCamera(&cam);
    cam.type = mjCAMERA_FIXED;
    cam.fixedcamid = cam_id[static_cast<int>(id)];
    mjv_updateScene(m, d, &opt, nullptr, &cam, mjCAT_ALL, &scn);
    draw_planes_last();
    if (!c.floor_texture) untextured_planes();
    lap.add(prof.scene);
    const mjrRect rect{0, 0, w, h};
    // MuJoCo clears the whole offscreen buffer (sized for the largest camera, the 1280x720
    // overview); the scissor keeps the clear to this camera's rectangle
    gl->scissor(w, h);
    mjr_render(rect, &scn, &con);
    if (profiling) gl->finish();
    lap.add(prof.raster);
    const bool want_depth = raw || sensor;
    mjr_readPixels(rgb ? rgb_buf.data() : nullptr, want_depth ? depth_buf.data() : nullptr, rect,
                   &con);
    lap.add(prof.readback);
    if (rgb) {
      if (rgb->width != w || rgb->height != h) rgb->resize(w, h);
      for (int r = 0; r < h; ++r)
        std::memcpy(&rgb->data[static_cast<std::size_t>(r) * w * 3],
                    &rgb_buf[static_cast<std::size_t>(h - 1 - r) * w * 3],
                    static_cast<std::size_t>(w) * 3);
    }
    if (want_depth) {
      hal::DepthImage& z = raw ? *raw : raw_tmp;
      if (z.width != w || z.height != h) z.resize(w, h);
      const double extent = m->stat.extent;
      const double zn = m->vis.map.znear * extent, zf = m->vis.map.zfar * extent;
      for (int r = 0; r < h; ++r) {
        const float* src = &depth_buf[static_cast<std::size_t>(h - 1 - r) * w];
        float* dst = &z.data[static_cast<std::size_t>(r) * w];
        for (int u = 0; u < w; ++u) {
          const double dv = src[u];
          dst[u] = dv >= 1.0 ? 0.f : static_cast<float>(zn / (1.0 - dv * (1.0 - zn / zf)));
        }
      }
      lap.add(prof.convert);
      if (sensor) apply_kinect_model(c, intrinsics(id), z, *sensor, noise_seed);
      lap.add(prof.model);
    } else {
      lap.add(prof.convert);
    }
    if (profiling) ++prof.frames;
  }

  Pose T_world_camera(CameraId id) const {
    const int c = cam_id[static_cast<int>(id)];
    Eigen::Matrix3d R;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R(i, j) = d->cam_xmat[9 * c + 3 * i + j];
    Pose T = Pose::Identity();
    T.linear() = R * Eigen::Vector3d(1, -1, -1).asDiagonal();
    T.translation() =
        Eigen::Vector3d(d->cam_xpos[3 * c], d->cam_xpos[3 * c + 1], d->cam_xpos[3 * c + 2]);
    return T;
  }

  Pose body_pose(int b) const {
    Pose T = Pose::Identity();
    T.translation() = Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
    T.linear() = Eigen::Quaterniond(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2],
                                    d->xquat[4 * b + 3])
                     .toRotationMatrix();
    return T;
  }

  Pose T_world_belt() const { return model::T_world_belt(cfg.conveyor); }

  void park(int s) {
    const Eigen::Vector3d p = park_position(s);
    double* q = d->qpos + part_qadr[static_cast<std::size_t>(s)];
    q[0] = p.x();
    q[1] = p.y();
    q[2] = p.z();
    q[3] = 1;
    q[4] = q[5] = q[6] = 0;
    std::fill(d->qvel + part_dadr[static_cast<std::size_t>(s)],
              d->qvel + part_dadr[static_cast<std::size_t>(s)] + 6, 0.0);
  }

  void set_part_pose(int s, const Pose& T) {
    double* q = d->qpos + part_qadr[static_cast<std::size_t>(s)];
    const Eigen::Quaterniond qq(T.rotation());
    q[0] = T.translation().x();
    q[1] = T.translation().y();
    q[2] = T.translation().z();
    q[3] = qq.w();
    q[4] = qq.x();
    q[5] = qq.y();
    q[6] = qq.z();
    std::fill(d->qvel + part_dadr[static_cast<std::size_t>(s)],
              d->qvel + part_dadr[static_cast<std::size_t>(s)] + 6, 0.0);
  }

  int spawn(int type, double x, double lateral, double yaw, int pose) {
    int slot = -1;
    double oldest = 1e300;
    for (std::size_t s = 0; s < parts.size(); ++s) {
      if (parts[s].type != type) continue;
      if (parts[s].phase == PartPhase::kParked) {
        slot = static_cast<int>(s);
        break;
      }
      if (parts[s].phase == PartPhase::kMissed && parts[s].spawn_time_s < oldest) {
        oldest = parts[s].spawn_time_s;
        slot = static_cast<int>(s);
      }
    }
    if (slot < 0) return -1;
    const auto& sp =
        types[static_cast<std::size_t>(type)].stable_poses[static_cast<std::size_t>(pose)];
    Pose T = T_world_belt();
    T.translate(Eigen::Vector3d(x, lateral, sp.origin_height_m + 0.001));
    T.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    T.rotate(sp.R_rest_part);
    set_part_pose(slot, T);
    auto& ps = parts[static_cast<std::size_t>(slot)];
    ps.phase = PartPhase::kOnBelt;
    ps.stable_pose = pose;
    ps.spawn_time_s = d->time;
    ps.platform = -1;
    missed_since[static_cast<std::size_t>(slot)] = -1.0;
    placed_since[static_cast<std::size_t>(slot)] = -1.0;
    ++counters.spawned;
    ps.serial = counters.spawned;
    return slot;
  }

  void run_spawner() {
    if (!spawner_on || d->time + 1e-12 < next_spawn) return;
    if (spawn_limit > 0 && counters.spawned >= spawn_limit) return;
    const auto& sc = cfg.spawner;
    // singulating feeder: wait until the entry is clear (the belt may stand for a pick)
    const Pose T_belt_world = T_world_belt().inverse();
    for (const auto& p : parts) {
      if (p.phase != PartPhase::kOnBelt) continue;
      const Eigen::Vector3d pb = T_belt_world * p.T_world_part.translation();
      if (std::abs(pb.x() - sc.entry_x_m) < sc.entry_clearance_m && std::abs(pb.z()) < 0.2) return;
    }
    // random order: the types come in shuffled rounds, each type once per round
    if (bag_pos >= bag.size()) {
      bag = sc.types;
      std::shuffle(bag.begin(), bag.end(), rng);
      bag_pos = 0;
    }
    const std::string& name = bag[bag_pos++];
    int type = -1;
    for (std::size_t t = 0; t < types.size(); ++t)
      if (types[t].name == name) type = static_cast<int>(t);
    const double lateral =
        std::uniform_real_distribution<double>(-sc.lateral_offset_m, sc.lateral_offset_m)(rng);
    const double yaw =
        std::uniform_real_distribution<double>(-sc.yaw_range_rad, sc.yaw_range_rad)(rng);
    const int pose = static_cast<int>(std::uniform_int_distribution<std::size_t>(
        0, types[static_cast<std::size_t>(type)].stable_poses.size() - 1)(rng));
    (void)spawn(type, sc.entry_x_m, lateral, yaw, pose);
    next_spawn += std::uniform_real_distribution<double>(sc.interval_min_s, sc.interval_max_s)(rng);
  }

  void gripper_control() {
    const auto& gc = cfg.gripper;
    const auto& g = mj.gripper;
    const double t = d->time, dt = m->opt.timestep;
    double target[5];
    double fmax[5];
    const bool active = gcmd.activate;
    if (!active) {
      gstat.activated = false;
      activation_until = -1.0;
    } else if (!gstat.activated) {
      if (activation_until < 0) activation_until = t + 0.5;  // assumed activation time
      if (t >= activation_until) gstat.activated = true;
    }
    const double F = hal::gripper_force_newton(gcmd.force);
    const double v = hal::gripper_speed_mps(gcmd.speed);
    const hal::GripperMode mode = gstat.activated ? gcmd.mode : gstat.mode;
    const double opening = hal::gripper_opening_m(gstat.activated && gcmd.go ? gcmd.position : 0);
    const model::FingerJoints ft = finger_targets(gc, g, mode, opening);
    target[0] = ft.a;
    target[1] = ft.spread_b;
    target[2] = ft.b;
    target[3] = ft.spread_c;
    target[4] = ft.c;
    if (mode == hal::GripperMode::kScissor) {
      fmax[0] = F;
      fmax[1] = fmax[3] = F / 2;
      fmax[2] = fmax[4] = 100.0;
    } else {
      // the single finger pushes with twice the force of each of the two opposing ones
      fmax[0] = F;
      fmax[2] = fmax[4] = F / 2;
      fmax[1] = fmax[3] = 100.0;
    }
    if (!gcmd.go && gstat.activated) {
      for (int k = 0; k < 5; ++k) target[k] = g_ramp[k];  // stop where the request is now
    }
    const double kp = gc.finger_gain;
    const double kd = 2.0 * std::sqrt(kp * 0.1);
    const bool scissor = mode == hal::GripperMode::kScissor;
    bool ramp_done = true;
    for (int k = 0; k < 5; ++k) {
      const double q = d->qpos[g_qadr[k]], qd = d->qvel[g_dadr[k]];
      if (g_locked[k] && std::abs(g_lock_for[k] - target[k]) > 1e-12)
        g_locked[k] = false;  // new request
      const double step = (k == 1 || k == 3) && !scissor ? 0.1 * dt : v * dt;
      if (!g_locked[k]) g_ramp[k] += std::clamp(target[k] - g_ramp[k], -step, step);
      const bool at_target = std::abs(g_ramp[k] - target[k]) <= 1e-9;
      if (!at_target && !g_locked[k]) ramp_done = false;
      // the motor stops once it stalls on an object short of the request; the linkage then holds
      // the finger where it is, pressed with the grip force (Robotiq behaviour, thesis §4.1.3)
      const bool closing_down = scissor && (k == 1 || k == 3);
      const double short_by = closing_down ? q - target[k] : target[k] - q;
      const bool grips = scissor ? (k == 1 || k == 3) : (k == 0 || k == 2 || k == 4);
      if (!g_locked[k] && grips && at_target && short_by > 0.002 && std::abs(qd) < 0.005 &&
          gstat.activated && gcmd.go) {
        g_locked[k] = true;
        g_lock_for[k] = target[k];
        g_lock_q[k] = q;
        g_ramp[k] = q + (closing_down ? -1.0 : 1.0) * fmax[k] / kp;
      }
      double u = kp * (g_ramp[k] - q) - kd * qd;
      if (!gstat.activated && !active) u = 0.0;  // unpowered
      // a held finger resists more than the motor pushes (non-backdrivable linkage)
      const double limit = g_locked[k] ? 3.0 * fmax[k] : fmax[k];
      d->ctrl[g_act[k]] = std::clamp(u, -limit, limit);
    }
    bool slow = true;
    for (int k : {0, 1, 2, 3, 4})
      if (std::abs(d->qvel[g_dadr[k]]) > 0.005) slow = false;
    // a stalled finger that has advanced most of the way its grip force would take it without
    // the object (F / kp) has lost the object; a part working in the grasp moves it far less
    auto holds = [&](int k) {
      if (!g_locked[k]) return false;
      const double adv = (scissor ? -1.0 : 1.0) * (d->qpos[g_qadr[k]] - g_lock_q[k]);
      return adv < 0.6 * fmax[k] / kp;
    };
    const bool stalled_short =
        scissor ? (holds(1) && holds(3)) : (holds(0) && (holds(2) || holds(4)));
    gstat.stamp_ns = steps * dt_ns;
    gstat.mode = mode;
    gstat.mode_changing = std::abs(d->qpos[g_qadr[1]] - target[1]) > 0.002 && !scissor;
    // latched like the Robotiq gOBJ status: once the fingers stalled on the object it stays
    // reported (the fingers may jiggle with the held part) until a finger runs on (object lost)
    // or a new request comes
    gstat.object_detected = gstat.activated && gcmd.go && ramp_done && stalled_short;
    gstat.moving = gstat.activated && !gstat.object_detected && (!ramp_done || !slow);
    gstat.fault = false;
    // the pad opening: between A and the less advanced of B and C (scissor: between B and C)
    const double open_now = scissor ? d->qpos[g_qadr[1]] + d->qpos[g_qadr[3]] - gc.pad_width_m
                                    : 2 * g.half_open - d->qpos[g_qadr[0]] -
                                          std::min(d->qpos[g_qadr[2]], d->qpos[g_qadr[4]]);
    gstat.opening_m = std::max(0.0, open_now);
    gstat.position = hal::gripper_position_for_opening(gstat.opening_m);
  }

  void light_sensor() {
    const auto& cv = cfg.conveyor;
    const mjtNum pnt[3] = {cv.center_xy.x() + cv.light_sensor_x_m,
                           cv.center_xy.y() - cv.width_m / 2 - 0.001,
                           cv.top_height_m + cv.light_sensor_height_m};
    const mjtNum dir[3] = {0, 1, 0};
    const mjtByte groups[mjNGROUP] = {0, 0, 0, 1, 0, 0};
    int geom = -1;
    const mjtNum dist = mj_ray(m, d, pnt, dir, groups, 0, -1, &geom);
    const bool raw = dist >= 0 && dist <= cv.width_m + 0.002;
    const std::int64_t now = steps * dt_ns;
    auto push = [&](bool b) {
      if (edge_count < kEdgeQueue) {
        edge_stamp[edge_count] = now;
        edge_blocked[edge_count] = b;
        ++edge_count;
      }
    };
    if (raw) {
      clear_since = -1.0;
      if (!beam) {
        beam = true;
        ++counters.light_edges;
        push(true);
      }
    } else if (beam) {
      if (clear_since < 0) clear_since = d->time;
      if (d->time - clear_since >= cv.light_sensor_off_delay_s - 1e-12) {
        beam = false;
        push(false);
      }
    }
  }

  void classify_parts() {
    const auto& cv = cfg.conveyor;
    const Eigen::Vector3d tool(d->site_xpos[3 * tool_site], d->site_xpos[3 * tool_site + 1],
                               d->site_xpos[3 * tool_site + 2]);
    for (std::size_t s = 0; s < parts.size(); ++s) {
      auto& ps = parts[s];
      if (ps.phase == PartPhase::kParked) {
        park(static_cast<int>(s));
        continue;
      }
      const int b = part_body[s];
      ps.T_world_part = body_pose(b);
      const double* v = d->qvel + part_dadr[s];
      ps.velocity = Eigen::Vector3d(v[0], v[1], v[2]);
      ps.angular_velocity = Eigen::Vector3d(v[3], v[4], v[5]);
      const Eigen::Vector3d p = ps.T_world_part.translation();
      if (ps.phase == PartPhase::kOnPlatform && cfg.spawner.clear_platforms_after_s > 0 &&
          d->time - placed_since[s] > cfg.spawner.clear_platforms_after_s) {
        // the downstream station takes the part away (the placement stays recorded)
        ps.phase = PartPhase::kParked;
        ps.platform = -1;
        ps.serial = 0;
        park(static_cast<int>(s));
        continue;
      }
      if (ps.phase == PartPhase::kMissed) {
        // recycle parts lying on the floor after 2 s (they stay counted as missed)
        if (d->time - missed_since[s] > 2.0) {
          ps.phase = PartPhase::kParked;
          park(static_cast<int>(s));
        }
        continue;
      }
      const bool near_tool_now = (p - tool).norm() < 0.08;
      {
        // on a platform (its top may be close to the belt's height, e.g. 0.25 vs 0.30 m), or
        // fallen to the floor
        bool on_platform = false;
        int platform = -1;
        for (std::size_t k = 0; k < cfg.platforms.size(); ++k) {
          const auto& pl = cfg.platforms[k];
          if (std::abs(p.x() - pl.center.x()) < pl.size_xy.x() / 2 &&
              std::abs(p.y() - pl.center.y()) < pl.size_xy.y() / 2 &&
              p.z() > pl.center.z() - 0.01 && p.z() < pl.center.z() + 0.1) {
            on_platform = true;
            platform = static_cast<int>(k);
          }
        }
        if (!on_platform && p.z() < cv.top_height_m - 0.1 && p.z() < 0.2) {
          ps.phase = PartPhase::kMissed;
          missed_since[s] = d->time;
          ++counters.missed;
          continue;
        }
        if (on_platform && ps.phase != PartPhase::kOnPlatform && ps.velocity.norm() < 0.01 &&
            !(gstat.object_detected && near_tool_now)) {
          ps.phase = PartPhase::kOnPlatform;
          ps.platform = platform;
          placed_since[s] = d->time;
          placements.push_back({static_cast<int>(s), ps.type, platform, d->time, ps.T_world_part});
          ++counters.placed;
          continue;
        }
        if (ps.phase == PartPhase::kOnPlatform) continue;
      }
      if (gstat.object_detected && near_tool_now)
        ps.phase = PartPhase::kHeld;
      else if (ps.phase == PartPhase::kHeld)
        ps.phase = PartPhase::kOnBelt;  // released (classified again below)
      if (ps.phase == PartPhase::kOnPlatform || ps.phase == PartPhase::kHeld) continue;
      ps.phase = PartPhase::kOnBelt;
    }
  }

  // the grasp target: the part nearest the tool centre within 15 cm (parts on the belt are >= 0.24
  // m apart: spawner interval x speed); -1 when none
  int grasp_target() const noexcept {
    const Eigen::Vector3d tool(d->site_xpos[3 * tool_site], d->site_xpos[3 * tool_site + 1],
                               d->site_xpos[3 * tool_site + 2]);
    int target = -1;
    double best = 0.15;
    for (std::size_t s = 0; s < parts.size(); ++s) {
      if (parts[s].phase == PartPhase::kParked) continue;
      const double dist = (parts[s].T_world_part.translation() - tool).norm();
      if (dist < best) {
        best = dist;
        target = static_cast<int>(s);
      }
    }
    return target;
  }

  // contact `i` touching (not just within the margin) between an arm (contype 4) / gripper (8)
  // geom `ga` and a geom `gb` of anything else
  bool arm_touch(int i, int& ga, int& gb) const noexcept {
    constexpr int kArmBits = 4 | 8;
    const mjContact& c = d->contact[i];
    if (c.dist > 1e-4) return false;
    ga = c.geom1, gb = c.geom2;
    if ((m->geom_contype[ga] & kArmBits) == 0) std::swap(ga, gb);
    return (m->geom_contype[ga] & kArmBits) != 0 && (m->geom_contype[gb] & kArmBits) == 0;
  }

  // contacts of arm (contype 4) / gripper (8) geoms with the environment (1) or a part (2) other
  // than the one being grasped (grasp_target())
  void count_arm_contacts() {
    const int exempt = grasp_target();
    touching_prev.swap(touching);
    touching.clear();
    for (int i = 0; i < d->ncon; ++i) {
      int ga = 0, gb = 0;
      if (!arm_touch(i, ga, gb)) continue;
      const int arm_body = m->geom_bodyid[ga];
      const int other_body = m->geom_bodyid[gb];
      // the first link turns on the base, which stands on the floor: their touch is the mounting
      if (m->body_weldid[m->body_parentid[arm_body]] == 0 && m->geom_type[gb] == mjGEOM_PLANE)
        continue;
      const int slot = body_part[static_cast<std::size_t>(other_body)];
      if (slot >= 0 && slot == exempt) continue;
      // parts are keyed by body, the fixed cell by geom (the world body holds them all)
      const std::int64_t other = slot >= 0 ? 100000 + other_body : gb;
      const std::int64_t key = static_cast<std::int64_t>(arm_body) * 1000000 + other;
      if (std::find(touching.begin(), touching.end(), key) != touching.end()) continue;
      if (touching.size() < touching.capacity()) touching.push_back(key);
      if (std::find(touching_prev.begin(), touching_prev.end(), key) != touching_prev.end())
        continue;
      ArmContact e;
      e.t_s = d->time;
      const char* an = mj_id2name(m, mjOBJ_BODY, arm_body);
      e.arm_body = an ? an : fmt::format("body{}", arm_body);
      if (slot >= 0) {
        e.other = fmt::format(
            "part{} ({})", slot,
            types[static_cast<std::size_t>(parts[static_cast<std::size_t>(slot)].type)].name);
      } else {
        const char* gn = mj_id2name(m, mjOBJ_GEOM, gb);
        e.other = gn ? gn : (other_body == 0 ? "conveyor_frame" : fmt::format("geom{}", gb));
      }
      contact_log.push_back(std::move(e));
    }
  }

  // unplanned contacts of arm (contype 4) / gripper (8) geoms with parts (see
  // World::part_contact_episodes); no allocation: the keys and the log have reserved capacity
  void count_part_contacts() {
    constexpr double kReleaseGrace = 1.0;  // [s] the fingers open and the released part drops
    const int target = grasp_target();
    // every close command is position 255 (hal::GripperAction::set(true), the tracking cells)
    const bool closing = gstat.activated && gcmd.go && gcmd.position == 255;
    if (closing && !close_request) grasp_part = target;  // the part the close is on
    if (!closing && close_request) release_until = d->time + kReleaseGrace;
    close_request = closing;
    const bool releasing = !closing && d->time < release_until;
    GripState grip = GripState::kOpen;
    if (closing)
      grip = gstat.object_detected ? GripState::kHolding : GripState::kClosing;
    else if (releasing)
      grip = GripState::kReleasing;
    // a pair apart for less than kGap is the same episode (a sliding pad chatters on and off)
    constexpr double kGap = 0.1;  // [s]
    for (std::size_t k = 0; k < part_touching.size();) {
      if (d->time - part_touching[k].second > kGap) {
        part_touching[k] = part_touching.back();
        part_touching.pop_back();
      } else {
        ++k;
      }
    }
    for (int i = 0; i < d->ncon; ++i) {
      int ga = 0, gb = 0;
      if (!arm_touch(i, ga, gb)) continue;
      const int part_body_id = m->geom_bodyid[gb];
      const int slot = body_part[static_cast<std::size_t>(part_body_id)];
      if (slot < 0) continue;
      const bool hand = (m->geom_contype[ga] & 8) != 0;
      if (hand && slot == grasp_part && (closing || releasing))
        continue;  // the planned grasp and release
      const std::int64_t key = static_cast<std::int64_t>(ga) * 1000000 + part_body_id;
      const auto it = std::find_if(part_touching.begin(), part_touching.end(),
                                   [key](const auto& e) { return e.first == key; });
      if (it != part_touching.end()) {
        it->second = d->time;
        continue;
      }
      if (part_touching.size() < part_touching.capacity()) part_touching.emplace_back(key, d->time);
      ++part_contacts;
      if (part_contact_log.size() < World::kPartContactLogCapacity)
        part_contact_log.push_back({d->time, slot, ga, gb, slot == target, grip, contact_label});
    }
  }

  void stream_cameras() {
    const std::int64_t now = steps * dt_ns;
    if (streaming[0] && now >= next_tick[0]) {
      next_tick[0] += tick_ns[0];
      const std::uint64_t s = seq[0] + 1;
      std::lock_guard<std::mutex> lock(frame_mutex);
      render(CameraId::kKinect, &kinect_frame.rgb, &raw_tmp, &kinect_frame.depth,
             mix(cfg.seed ^ (s * 0x100000001B3ull)));
      kinect_frame.stamp_ns = now;
      kinect_frame.sequence = seq[0] = s;
      kinect_frame.intrinsics = intrinsics(CameraId::kKinect);
    }
    if (streaming[1] && now >= next_tick[1]) {
      next_tick[1] += tick_ns[1];
      std::lock_guard<std::mutex> lock(frame_mutex);
      render(CameraId::kWebcam, &webcam_frame.rgb, nullptr, nullptr, 0);
      webcam_frame.stamp_ns = now;
      webcam_frame.sequence = ++seq[1];
      webcam_frame.intrinsics = intrinsics(CameraId::kWebcam);
    }
  }

  // xfrc_applied acts at the body's centre of mass: the force at the tool point adds the moment
  // (p_tool - p_com) x F; positions are those of the last step's kinematics
  void apply_tool_wrench() noexcept {
    mjtNum* f = d->xfrc_applied + 6 * tool_body;
    const Eigen::Vector3d p_tool(d->site_xpos[3 * tool_site], d->site_xpos[3 * tool_site + 1],
                                 d->site_xpos[3 * tool_site + 2]);
    const Eigen::Vector3d p_com(d->xipos[3 * tool_body], d->xipos[3 * tool_body + 1],
                                d->xipos[3 * tool_body + 2]);
    const Eigen::Vector3d moment = push_torque + (p_tool - p_com).cross(push_force);
    for (int i = 0; i < 3; ++i) {
      f[i] = push_force[i];
      f[3 + i] = moment[i];
    }
  }

  void step() {
    d->ctrl[belt_act] = belt_cmd;
    gripper_control();
    apply_tool_wrench();
    mj_step(m, d);
    ++steps;
    // the belt body slides by v dt each step; that is the travel, then it returns to 0
    travel += d->qpos[belt_qadr];
    d->qpos[belt_qadr] = 0.0;
    mj_kinematics(m, d);
    int total = 0;
    for (int i = 0; i < mjNWARNING; ++i) total += d->warning[i].number;
    counters.warnings = total;
    classify_parts();
    count_arm_contacts();
    count_part_contacts();
    light_sensor();
    run_spawner();
    if (render_ready) stream_cameras();
  }
};

World::World(const model::CellConfig& config, const std::optional<ArmDescription>& arm, bool render)
    : impl_(std::make_unique<Impl>()) {
  mju_user_error = mujoco_error;
  impl_->cfg = config;
  impl_->arm = arm;
  impl_->types =
      model::load_parts((std::filesystem::path(config.data_dir) / config.parts_dir).string());
  for (const auto& t : config.spawner.types) {
    bool found = false;
    for (const auto& p : impl_->types) found |= p.name == t;
    if (!found)
      throw ConfigError(
          config.source, "spawner.types",
          "unknown part type '" + t + "' (not in " + config.parts_dir + "/parts.yaml)");
  }
  impl_->build();
  if (render) impl_->init_render();
}

World::~World() = default;

void World::step() { impl_->step(); }
double World::time_s() const noexcept {
  return static_cast<double>(impl_->steps) * impl_->m->opt.timestep;
}
std::int64_t World::time_ns() const noexcept { return impl_->steps * impl_->dt_ns; }
std::int64_t World::step_count() const noexcept { return impl_->steps; }
double World::timestep_s() const noexcept { return impl_->m->opt.timestep; }

int World::arm_dof() const noexcept { return static_cast<int>(impl_->arm_qadr.size()); }
bool World::has_arm() const noexcept { return impl_->arm.has_value(); }
bool World::set_arm_torque(const Eigen::VectorXd& tau) noexcept {
  if (tau.size() != arm_dof() || !tau.allFinite()) return false;
  for (int i = 0; i < arm_dof(); ++i)
    impl_->d->ctrl[impl_->arm_act[static_cast<std::size_t>(i)]] =
        std::clamp(tau[i], -impl_->arm_limit[i], impl_->arm_limit[i]);
  return true;
}
void World::arm_state(Eigen::VectorXd& q, Eigen::VectorXd& qd,
                      Eigen::VectorXd& tau) const noexcept {
  const int n = arm_dof();
  for (int i = 0; i < n && i < q.size() && i < qd.size() && i < tau.size(); ++i) {
    q[i] = impl_->d->qpos[impl_->arm_qadr[static_cast<std::size_t>(i)]];
    qd[i] = impl_->d->qvel[impl_->arm_dadr[static_cast<std::size_t>(i)]];
    tau[i] = impl_->d->actuator_force[impl_->arm_act[static_cast<std::size_t>(i)]];
  }
}
Eigen::VectorXd World::arm_torque_limits() const { return impl_->arm_limit; }
void World::set_arm_configuration(const Eigen::VectorXd& q) {
  if (q.size() != arm_dof()) throw Error("set_arm_configuration: wrong size");
  for (int i = 0; i < arm_dof(); ++i) {
    impl_->d->qpos[impl_->arm_qadr[static_cast<std::size_t>(i)]] = q[i];
    impl_->d->qvel[impl_->arm_dadr[static_cast<std::size_t>(i)]] = 0.0;
  }
  mj_forward(impl_->m, impl_->d);
}
bool World::set_tool_wrench(const Eigen::Vector3d& force_world_N,
                            const Eigen::Vector3d& torque_world_Nm) noexcept {
  if (!force_world_N.allFinite() || !torque_world_Nm.allFinite()) return false;
  impl_->push_force = force_world_N;
  impl_->push_torque = torque_world_Nm;
  return true;
}
Vector6d World::tool_wrench() const noexcept {
  Vector6d w;
  w << impl_->push_force, impl_->push_torque;
  return w;
}
Pose World::T_world_flange() const noexcept { return impl_->body_pose(impl_->flange_body); }
bool World::geom_pose(const std::string& name, Pose& T_world_geom) const {
  const int g = mj_name2id(impl_->m, mjOBJ_GEOM, name.c_str());
  if (g < 0) return false;
  const auto* d = impl_->d;
  T_world_geom = Pose::Identity();
  T_world_geom.translation() =
      Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = d->geom_xmat[9 * g + 3 * i + j];
  T_world_geom.linear() = R;
  return true;
}

Pose World::T_world_tool() const noexcept {
  const auto* d = impl_->d;
  const int s = impl_->tool_site;
  Pose T = Pose::Identity();
  T.translation() =
      Eigen::Vector3d(d->site_xpos[3 * s], d->site_xpos[3 * s + 1], d->site_xpos[3 * s + 2]);
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = d->site_xmat[9 * s + 3 * i + j];
  T.linear() = R;
  return T;
}
bool World::solve_tool_pose(const Pose& T_target, Eigen::VectorXd& q) const {
  const mjModel* m = impl_->m;
  mjData* d = mj_makeData(m);
  mju_copy(d->qpos, impl_->d->qpos, m->nq);
  const int n = arm_dof();
  if (q.size() != n) q.setZero(n);
  std::vector<mjtNum> jacp(3 * static_cast<std::size_t>(m->nv)),
      jacr(3 * static_cast<std::size_t>(m->nv));
  bool ok = false;
  for (int it = 0; it < 500 && !ok; ++it) {
    for (int i = 0; i < n; ++i) d->qpos[impl_->arm_qadr[static_cast<std::size_t>(i)]] = q[i];
    mj_kinematics(m, d);
    mj_comPos(m, d);
    const int s = impl_->tool_site;
    const Eigen::Vector3d p(d->site_xpos[3 * s], d->site_xpos[3 * s + 1], d->site_xpos[3 * s + 2]);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = d->site_xmat[9 * s + 3 * r + c];
    Vector6d e;
    e.head<3>() = T_target.translation() - p;
    e.tail<3>() = rotation_vector(T_target.rotation() * R.transpose());
    if (e.head<3>().norm() < 1e-3 && e.tail<3>().norm() < 1e-2) {
      ok = true;
      break;
    }
    mj_jacSite(m, d, jacp.data(), jacr.data(), s);
    Eigen::MatrixXd J(6, n);
    for (int i = 0; i < n; ++i) {
      const int dof = impl_->arm_dadr[static_cast<std::size_t>(i)];
      for (int r = 0; r < 3; ++r) {
        J(r, i) = jacp[static_cast<std::size_t>(r * m->nv + dof)];
        J(3 + r, i) = jacr[static_cast<std::size_t>(r * m->nv + dof)];
      }
    }
    const Eigen::MatrixXd A = J * J.transpose() + 1e-4 * Eigen::MatrixXd::Identity(6, 6);
    Eigen::VectorXd dq = J.transpose() * A.ldlt().solve(e);
    const double norm = dq.norm();
    if (norm > 0.2) dq *= 0.2 / norm;
    q += dq;
    for (int i = 0; i < n; ++i) {
      const int j = m->dof_jntid[impl_->arm_dadr[static_cast<std::size_t>(i)]];
      if (m->jnt_limited[j]) q[i] = std::clamp(q[i], m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
    }
  }
  mj_deleteData(d);
  return ok;
}

void World::arm_bias_torque(Eigen::VectorXd& tau) const noexcept {
  for (int i = 0; i < arm_dof() && i < tau.size(); ++i)
    tau[i] = impl_->d->qfrc_bias[impl_->arm_dadr[static_cast<std::size_t>(i)]];
}

Eigen::MatrixXd World::arm_mass_matrix() const {
  const mjModel* m = impl_->m;
  mjData* d = impl_->d;
  std::vector<mjtNum> full(static_cast<std::size_t>(m->nv) * m->nv);
  mj_fullM(m, full.data(), d->qM);
  const auto n = static_cast<Eigen::Index>(impl_->arm_dadr.size());
  Eigen::MatrixXd M(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      M(i, j) =
          full[static_cast<std::size_t>(impl_->arm_dadr[static_cast<std::size_t>(i)]) * m->nv +
               impl_->arm_dadr[static_cast<std::size_t>(j)]];
  return M;
}

void World::set_belt_speed(double v) noexcept {
  impl_->belt_cmd = std::isfinite(v) ? std::clamp(v, 0.0, impl_->cfg.conveyor.max_speed_mps) : 0.0;
}
double World::belt_speed_command() const noexcept { return impl_->belt_cmd; }
double World::belt_speed() const noexcept { return impl_->d->qvel[impl_->belt_dadr]; }
double World::belt_travel_m() const noexcept { return impl_->travel; }
std::int64_t World::encoder_counts() const noexcept {
  return static_cast<std::int64_t>(
      std::floor(impl_->travel * impl_->cfg.conveyor.encoder_counts_per_metre));
}
bool World::beam_blocked() const noexcept { return impl_->beam; }
int World::pop_light_edges(std::int64_t* stamps, bool* blocked, int capacity) noexcept {
  const int n = std::min(capacity, impl_->edge_count);
  for (int i = 0; i < n; ++i) {
    stamps[i] = impl_->edge_stamp[i];
    blocked[i] = impl_->edge_blocked[i];
  }
  for (int i = n; i < impl_->edge_count; ++i) {
    impl_->edge_stamp[i - n] = impl_->edge_stamp[i];
    impl_->edge_blocked[i - n] = impl_->edge_blocked[i];
  }
  impl_->edge_count -= n;
  return n;
}

void World::set_gripper_command(const hal::GripperCommand& cmd) noexcept { impl_->gcmd = cmd; }
const hal::GripperStatus& World::gripper_status() const noexcept { return impl_->gstat; }
Eigen::VectorXd World::gripper_joints() const {
  Eigen::VectorXd q(5);
  for (int k = 0; k < 5; ++k) q[k] = impl_->d->qpos[impl_->g_qadr[k]];
  return q;
}

const std::vector<model::PartType>& World::part_types() const noexcept { return impl_->types; }
int World::part_type_index(const std::string& name) const {
  for (std::size_t t = 0; t < impl_->types.size(); ++t)
    if (impl_->types[t].name == name) return static_cast<int>(t);
  return -1;
}
const std::vector<PartState>& World::parts() const noexcept { return impl_->parts; }
const WorldCounters& World::counters() const noexcept { return impl_->counters; }
void World::set_spawner_enabled(bool on) noexcept { impl_->spawner_on = on; }
void World::set_spawn_limit(int n) noexcept { impl_->spawn_limit = n < 0 ? 0 : n; }
const std::vector<PlacementEvent>& World::placements() const noexcept { return impl_->placements; }
int World::spawn_part(int type, double x, double lateral, double yaw, int pose) {
  if (type < 0 || type >= static_cast<int>(impl_->types.size()))
    throw Error("spawn_part: bad type index");
  if (pose < 0 ||
      pose >= static_cast<int>(impl_->types[static_cast<std::size_t>(type)].stable_poses.size()))
    throw Error("spawn_part: bad stable pose index");
  const int s = impl_->spawn(type, x, lateral, yaw, pose);
  mj_kinematics(impl_->m, impl_->d);
  return s;
}
void World::place_part(int part, const Pose& T) {
  impl_->set_part_pose(part, T);
  impl_->parts[static_cast<std::size_t>(part)].phase = PartPhase::kOnBelt;
  mj_kinematics(impl_->m, impl_->d);
}
void World::park_part(int part) {
  if (part < 0 || part >= static_cast<int>(impl_->parts.size()))
    throw Error("park_part: bad index");
  PartState& ps = impl_->parts[static_cast<std::size_t>(part)];
  ps.phase = PartPhase::kParked;
  ps.platform = -1;
  ps.serial = 0;
  impl_->park(part);
  mj_forward(impl_->m, impl_->d);
}

int World::clear_platforms() noexcept {
  int n = 0;
  for (std::size_t s = 0; s < impl_->parts.size(); ++s) {
    if (impl_->parts[s].phase != PartPhase::kOnPlatform) continue;
    impl_->parts[s].phase = PartPhase::kParked;
    impl_->park(static_cast<int>(s));
    ++n;
  }
  if (n > 0) mj_forward(impl_->m, impl_->d);
  return n;
}

int World::collision_episodes() const noexcept {
  return static_cast<int>(impl_->contact_log.size());
}
const std::vector<ArmContact>& World::collision_log() const noexcept { return impl_->contact_log; }
int World::part_contact_episodes() const noexcept { return impl_->part_contacts; }
const std::vector<PartContact>& World::part_contact_log() const noexcept {
  return impl_->part_contact_log;
}
void World::set_contact_label(const char* label) noexcept {
  impl_->contact_label = label ? label : "";
}
std::string World::geom_name(int geom) const {
  const char* n =
      geom >= 0 && geom < impl_->m->ngeom ? mj_id2name(impl_->m, mjOBJ_GEOM, geom) : nullptr;
  return n ? std::string(n) : fmt::format("geom{}", geom);
}

const char* to_string(GripState g) noexcept {
  switch (g) {
    case GripState::kOpen:
      return "open";
    case GripState::kClosing:
      return "closing";
    case GripState::kHolding:
      return "holding";
    case GripState::kReleasing:
      return "releasing";
  }
  return "?";
}
Pose World::T_world_belt() const noexcept { return impl_->T_world_belt(); }
Eigen::Vector3d World::marker_position() const noexcept {
  const int g = mj_name2id(impl_->m, mjOBJ_GEOM, "marker");
  return {impl_->d->geom_xpos[3 * g], impl_->d->geom_xpos[3 * g + 1],
          impl_->d->geom_xpos[3 * g + 2]};
}

hal::Intrinsics World::intrinsics(CameraId id) const noexcept { return impl_->intrinsics(id); }
Pose World::T_world_camera(CameraId id) const noexcept { return impl_->T_world_camera(id); }
void World::render(CameraId id, hal::RgbImage* rgb, hal::DepthImage* raw, hal::DepthImage* sensor) {
  std::lock_guard<std::mutex> lock(impl_->frame_mutex);
  impl_->render(id, rgb, raw, sensor,
                mix(impl_->cfg.seed ^ 0xC0FFEEull ^ static_cast<std::uint64_t>(impl_->steps)));
}
void World::set_camera_streaming(CameraId id, bool on) noexcept {
  const int c = static_cast<int>(id);
  impl_->streaming[c] = on && impl_->render_ready;
  impl_->next_tick[c] = time_ns();
}
bool World::latest_rgbd(hal::RgbdFrame& out, std::uint64_t since) const {
  std::lock_guard<std::mutex> lock(impl_->frame_mutex);
  if (impl_->kinect_frame.sequence == 0 || impl_->kinect_frame.sequence <= since) return false;
  out.stamp_ns = impl_->kinect_frame.stamp_ns;
  out.sequence = impl_->kinect_frame.sequence;
  out.frame_id = impl_->kinect_frame.frame_id;
  out.intrinsics = impl_->kinect_frame.intrinsics;
  out.rgb.width = impl_->kinect_frame.rgb.width;
  out.rgb.height = impl_->kinect_frame.rgb.height;
  out.rgb.data = impl_->kinect_frame.rgb.data;
  out.depth.width = impl_->kinect_frame.depth.width;
  out.depth.height = impl_->kinect_frame.depth.height;
  out.depth.data = impl_->kinect_frame.depth.data;
  return true;
}
bool World::latest_rgb(CameraId id, hal::RgbFrame& out, std::uint64_t since) const {
  if (id != CameraId::kWebcam) return false;
  std::lock_guard<std::mutex> lock(impl_->frame_mutex);
  const auto& f = impl_->webcam_frame;
  if (f.sequence == 0 || f.sequence <= since) return false;
  out.stamp_ns = f.stamp_ns;
  out.sequence = f.sequence;
  out.frame_id = f.frame_id;
  out.intrinsics = f.intrinsics;
  out.rgb.width = f.rgb.width;
  out.rgb.height = f.rgb.height;
  out.rgb.data = f.rgb.data;
  return true;
}
std::string World::gl_backend() const { return impl_->gl ? impl_->gl->backend() : "none"; }
void World::set_render_profiling(bool on) noexcept {
  std::lock_guard<std::mutex> lock(impl_->frame_mutex);
  impl_->profiling = on;
  for (auto& p : impl_->profile) p = RenderProfile{};
}
RenderProfile World::render_profile(CameraId id) const noexcept {
  std::lock_guard<std::mutex> lock(impl_->frame_mutex);
  return impl_->profile[static_cast<int>(id)];
}

const std::string& World::mjcf() const noexcept { return impl_->mj.xml; }
std::uint64_t World::state_hash() const noexcept {
  std::uint64_t h = 0xCBF29CE484222325ull;
  const auto* m = impl_->m;
  const auto* d = impl_->d;
  fnv(h, d->qpos, static_cast<std::size_t>(m->nq));
  fnv(h, d->qvel, static_cast<std::size_t>(m->nv));
  fnv(h, d->act, static_cast<std::size_t>(m->na));
  fnv(h, &impl_->travel, 1);
  fnv(h, &d->time, 1);
  return h;
}
const model::CellConfig& World::config() const noexcept { return impl_->cfg; }

}  // namespace trackpick::sim
