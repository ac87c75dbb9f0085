#pragma once
/// @file Model database (§5.2): per CAD part, partial views rendered from a sphere of viewpoints,
/// their global descriptors and roll histograms, the part's stable poses and symmetries.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "trackpick/perception/camera.hpp"
#include "trackpick/perception/mesh.hpp"
#include "trackpick/perception/stable_poses.hpp"

namespace trackpick::perception {

/// Global descriptor families (PCL).
enum class DescriptorType { vfh, cvfh, our_cvfh, esf };
/// "vfh" | "cvfh" | "our-cvfh" | "esf". @throws Error naming the value otherwise.
DescriptorType parse_descriptor(const std::string& text);
const char* descriptor_name(DescriptorType d);

/// Parameters of a DB build; a DB is only used with the parameters it was built with.
struct DbParams {
  double radius_m = 1.0;   ///< viewpoint sphere radius (§5.2; default 1 m from the issue)
  double step_deg = 20.0;  ///< requested viewpoint spacing; realised by an icosphere level
  DescriptorType descriptor = DescriptorType::vfh;
  MeshUnits units = MeshUnits::millimetres;
  double voxel_m = 0.003;  ///< downsampling of view clouds before descriptors (assumed: 3 mm,
                           ///< about twice the Kinect's axial noise at 1 m)
  double normal_radius_m = 0.01;            ///< normal estimation radius (assumed: 3 voxels)
  Intrinsics camera = kKinectV1Intrinsics;  ///< virtual camera for the views
  bool operator==(const DbParams&) const = default;
};

/// One rendered partial view of a part.
struct ModelView {
  Pose T_camera_part = Pose::Identity();  ///< part pose in the virtual camera frame
  Eigen::Vector3f centroid_camera = Eigen::Vector3f::Zero();  ///< view cloud centroid, camera frame
  std::vector<std::vector<float>> descriptors;  ///< one or more (CVFH: one per smooth cluster)
  std::vector<float> roll_histogram;            ///< normals' roll about the view axis (CRH-like)
  std::uint32_t num_points = 0;
  bool operator==(const ModelView& o) const {
    return T_camera_part.matrix() == o.T_camera_part.matrix() &&
           centroid_camera == o.centroid_camera && descriptors == o.descriptors &&
           roll_histogram == o.roll_histogram && num_points == o.num_points;
  }
};

/// One part type.
struct ModelEntry {
  std::string name;   ///< file stem
  TriangleMesh mesh;  ///< metres, part frame as in the CAD file
  MassProperties mass;
  std::vector<StablePose> stable_poses;
  Symmetry symmetry;
  std::vector<ModelView> views;
};

/// The database.
struct ModelDb {
  static constexpr std::uint32_t kFormatVersion = 1;
  DbParams params;
  std::vector<ModelEntry> models;
  double realised_step_deg = 0;  ///< mean angular spacing of the viewpoints actually used
};

/// Unit viewpoint directions on an icosphere whose spacing is closest to `step_deg`.
std::vector<Eigen::Vector3d> view_directions(double step_deg, double* realised_step_deg = nullptr);

/// Progress callback: (done, total, current model name).
using ProgressFn = std::function<void(std::size_t, std::size_t, const std::string&)>;

/// Build the entry of one mesh (views, descriptors, stable poses, symmetries).
ModelEntry build_model_entry(const std::string& name, const TriangleMesh& mesh,
                             const DbParams& params, const ProgressFn& progress = {});
/// Build a DB from every STL/PLY/OBJ file in `dir` (sorted by name). @throws Error if none.
ModelDb build_model_db(const std::string& dir, const DbParams& params,
                       const ProgressFn& progress = {});
/// List the mesh files (STL, PLY, OBJ, case-insensitive) of a folder, sorted.
std::vector<std::string> list_mesh_files(const std::string& dir);

/// Save in the versioned binary format (magic, version, parameters, payload, checksum).
void save_model_db(const std::string& path, const ModelDb& db);
/// Load and check magic, version and checksum. @throws Error naming the problem.
ModelDb load_model_db(const std::string& path);
/// Load and also demand the given build parameters. @throws Error listing the mismatch.
ModelDb load_model_db(const std::string& path, const DbParams& expected);
/// Human-readable difference of two parameter sets ("" when equal).
std::string describe_param_mismatch(const DbParams& a, const DbParams& b);

}  // namespace trackpick::perception
