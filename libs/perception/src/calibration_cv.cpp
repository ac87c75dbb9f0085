// Calibration with OpenCV: Zhang intrinsics, hand-eye / robot-world-hand-eye, PnP, FileStorage.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/calibration.hpp"

namespace trackpick::perception {

namespace {
cv::Mat camera_matrix(const Intrinsics& K) {
  return (cv::Mat_<double>(3, 3) << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
}
cv::Mat dist_mat(const std::vector<double>& d) {
  cv::Mat m(1, 5, CV_64F, cv::Scalar(0));
  for (std::size_t i = 0; i < d.size() && i < 5; ++i) m.at<double>(0, static_cast<int>(i)) = d[i];
  return m;
}
std::vector<cv::Point3f> board_points(const Board& b) {
  std::vector<cv::Point3f> p;
  for (int r = 0; r < b.rows; ++r)
    for (int c = 0; c < b.cols; ++c)
      p.emplace_back(static_cast<float>(c * b.square_m), static_cast<float>(r * b.square_m), 0.f);
  return p;
}
Pose to_pose(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat Rm;
  cv::Rodrigues(rvec, Rm);
  Eigen::Matrix3d R;
  cv::cv2eigen(Rm, R);
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return T;
}
void split(const std::vector<Pose>& Ts, std::vector<cv::Mat>& R, std::vector<cv::Mat>& t) {
  for (const auto& T : Ts) {
    cv::Mat r, tt;
    const Eigen::Matrix3d Rm = T.linear();
    const Eigen::Vector3d tv = T.translation();
    cv::eigen2cv(Rm, r);
    cv::eigen2cv(tv, tt);
    R.push_back(r);
    t.push_back(tt);
  }
}
Pose join(const cv::Mat& R, const cv::Mat& t) {
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(t, te);
  Pose T = Pose::Identity();
  T.linear() = Re;
  T.translation() = te;
  return T;
}
void check_pairs(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  if (a.size() != b.size())
    throw Error("hand-eye: " + std::to_string(a.size()) + " robot poses but " +
                std::to_string(b.size()) + " board poses");
  if (a.size() < 3)
    throw Error("hand-eye: need at least 3 robot poses, got " + std::to_string(a.size()));
}
// cornerSubPix's half window: at most 11 px, and under half the smallest corner spacing so
// that the window never reaches a neighbouring corner (small or foreshortened squares)
cv::Size subpix_window(const std::vector<cv::Point2f>& c, const Board& b) {
  double spacing = 1e9;
  for (int r = 0; r < b.rows; ++r)
    for (int k = 0; k < b.cols; ++k) {
      const auto& p = c[static_cast<std::size_t>(r * b.cols + k)];
      if (k + 1 < b.cols)
        spacing = std::min(
            spacing,
            static_cast<double>(cv::norm(p - c[static_cast<std::size_t>(r * b.cols + k + 1)])));
      if (r + 1 < b.rows)
        spacing = std::min(
            spacing,
            static_cast<double>(cv::norm(p - c[static_cast<std::size_t>((r + 1) * b.cols + k)])));
    }
  const int w = std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
  return {w, w};
}
}  // namespace

Board parse_board(const std::string& text, double square_m) {
  Board b;
  const auto x = text.find('x');
  try {
    if (x == std::string::npos) throw std::invalid_argument("no x");
    std::size_t used = 0;
    b.cols = std::stoi(text.substr(0, x), &used);
    b.rows = std::stoi(text.substr(x + 1));
  } catch (const std::exception&) {
    throw Error("board: '" + text + "' is not COLSxROWS (inner corners, e.g. 9x6)");
  }
  if (b.cols < 2 || b.rows < 2 || b.cols > 100 || b.rows > 100)
    throw Error("board: '" + text + "' needs 2..100 inner corners per side");
  if (!(square_m > 0 && square_m < 1))
    throw Error("square: " + std::to_string(square_m) + " m is outside (0, 1)");
  b.square_m = square_m;
  return b;
}

std::vector<GreyImage> read_images(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir + ": not a directory");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (e.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png"))
      files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(dir + ": no JPEG or PNG images");
  std::vector<GreyImage> out;
  for (const auto& f : files) {
    const cv::Mat m = cv::imread(f, cv::IMREAD_GRAYSCALE);
    if (m.empty()) throw Error(f + ": cannot read image");
    GreyImage g;
    g.width = m.cols;
    g.height = m.rows;
    g.pixels.assign(m.data, m.data + m.total());
    g.name = fs::path(f).filename().string();
    out.push_back(std::move(g));
  }
  return out;
}

IntrinsicsCalibration calibrate_intrinsics(const std::vector<GreyImage>& images, const Board& board,
                                           bool fix_aspect, bool fix_k3) {
  IntrinsicsCalibration cal;
  std::vector<std::vector<cv::Point2f>> img_pts;
  std::vector<std::vector<cv::Point3f>> obj_pts;
  cv::Size size;
  for (const auto& im : images) {
    cv::Mat m(im.height, im.width, CV_8UC1, const_cast<std::uint8_t*>(im.pixels.data()));
    if (size.area() == 0) size = m.size();
    if (m.size() != size) {
      throw Error(im.name + ": image is " + std::to_string(im.width) + "x" +
                  std::to_string(im.height) + ", the first was " + std::to_string(size.width) +
                  "x" + std::to_string(size.height));
    }
    std::vector<cv::Point2f> corners;
    const bool found =
        cv::findChessboardCorners(m, cv::Size(board.cols, board.rows), corners,
                                  cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (!found) {
      cal.images_rejected.push_back(im.name);
      continue;
    }
    cv::cornerSubPix(m, corners, subpix_window(corners, board), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    img_pts.push_back(corners);
    obj_pts.push_back(board_points(board));
    cal.images_used.push_back(im.name);
  }
  if (img_pts.size() < 3) {
    throw Error("calibrate: the board was found in only " + std::to_string(img_pts.size()) +
                " of " + std::to_string(images.size()) +
                " images (need 3); check --board COLSxROWS (inner corners)");
  }
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D;
  std::vector<cv::Mat> rv, tv;
  int flags = 0;
  if (fix_aspect) flags |= cv::CALIB_FIX_ASPECT_RATIO;  // initial K has fx/fy = 1
  if (fix_k3) flags |= cv::CALIB_FIX_K3;
  cal.rms_px = cv::calibrateCamera(obj_pts, img_pts, size, K, D, rv, tv, flags);
  cal.K.fx = K.at<double>(0, 0);
  cal.K.fy = K.at<double>(1, 1);
  cal.K.cx = K.at<double>(0, 2);
  cal.K.cy = K.at<double>(1, 2);
  cal.K.width = size.width;
  cal.K.height = size.height;
  for (int i = 0; i < static_cast<int>(D.total()); ++i) cal.dist.push_back(D.at<double>(i));
  return cal;
}

GreyImage render_board_image(const Intrinsics& K, const std::vector<double>& dist,
                             const Board& board, const Pose& T_camera_board, double noise_sigma,
                             unsigned seed) {
  constexpr int ss = 2;  // supersampling per axis
  std::vector<cv::Point2f> px;
  px.reserve(static_cast<std::size_t>(K.width * K.height * ss * ss));
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u)
      for (int a = 0; a < ss; ++a)
        for (int b = 0; b < ss; ++b)
          px.emplace_back(static_cast<float>(u - 0.5 + (a + 0.5) / ss),
                          static_cast<float>(v - 0.5 + (b + 0.5) / ss));
  std::vector<cv::Point2f> norm;
  cv::undistortPoints(px, norm, camera_matrix(K), dist_mat(dist), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-9));
  const Eigen::Matrix3d R = T_camera_board.linear();
  const Eigen::Vector3d o = T_camera_board.translation(), n = R.col(2);
  const double sq = board.square_m;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise_sigma);
  GreyImage img;
  img.width = K.width;
  img.height = K.height;
  img.pixels.resize(static_cast<std::size_t>(K.width * K.height));
  for (int i = 0; i < K.width * K.height; ++i) {
    double acc = 0;
    for (int s = 0; s < ss * ss; ++s) {
      const cv::Point2f& q = norm[static_cast<std::size_t>(i * ss * ss + s)];
      const Eigen::Vector3d ray(q.x, q.y, 1.0);
      const double den = n.dot(ray);
      double val = 90;  // background
      if (std::abs(den) > 1e-9) {
        const double t = n.dot(o) / den;
        if (t > 0) {
          const Eigen::Vector3d b = R.transpose() * (t * ray - o);
          const double ix = std::floor(b.x() / sq), iy = std::floor(b.y() / sq);
          const bool on_squares =
              ix >= -1 && ix <= board.cols - 1 && iy >= -1 && iy <= board.rows - 1;
          const bool on_margin = ix >= -2 && ix <= board.cols && iy >= -2 && iy <= board.rows;
          if (on_squares)
            val = (static_cast<long>(ix + iy) % 2 == 0) ? 30 : 225;
          else if (on_margin)
            val = 225;
        }
      }
      acc += val;
    }
    img.pixels[static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(std::clamp(acc / (ss * ss) + g(rng), 0.0, 255.0));
  }
  return img;
}

std::vector<Eigen::Vector3d> board_corner_points(const Board& b) {
  std::vector<Eigen::Vector3d> p;
  for (int r = 0; r < b.rows; ++r)
    for (int c = 0; c < b.cols; ++c) p.emplace_back(c * b.square_m, r * b.square_m, 0.0);
  return p;
}

bool find_board_corners(const GreyImage& image, const Board& board,
                        std::vector<Eigen::Vector2d>& out) {
  cv::Mat m(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(m, cv::Size(board.cols, board.rows), corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
    return false;
  cv::cornerSubPix(m, corners, subpix_window(corners, board), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  out.clear();
  for (const auto& c : corners) out.emplace_back(c.x, c.y);
  // the square diagonally outside corner 0 must be black: compare it with its white neighbour
  // (outside corner 0 along -y only), both extrapolated from the first corners
  auto mean_at = [&](const Eigen::Vector2d& p) {
    const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
    double sum = 0;
    int n = 0;
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du)
        if (u + du >= 0 && u + du < m.cols && v + dv >= 0 && v + dv < m.rows) {
          sum += m.at<std::uint8_t>(v + dv, u + du);
          ++n;
        }
    return n > 0 ? sum / n : 128.0;
  };
  const Eigen::Vector2d c0 = out[0], ex = out[1] - out[0],
                        ey = out[static_cast<std::size_t>(board.cols)] - out[0];
  const double diagonal = mean_at(c0 - 0.5 * ex - 0.5 * ey),
               side = mean_at(c0 + 0.5 * ex - 0.5 * ey);
  if (diagonal > side) std::reverse(out.begin(), out.end());
  return true;
}

Eigen::Vector2d project_point(const Intrinsics& K, const std::vector<double>& d,
                              const Eigen::Vector3d& p) {
  const double x = p.x() / p.z(), y = p.y() / p.z(), r2 = x * x + y * y;
  auto k = [&](std::size_t i) { return i < d.size() ? d[i] : 0.0; };
  const double radial = 1 + k(0) * r2 + k(1) * r2 * r2 + k(4) * r2 * r2 * r2;
  const double xd = x * radial + 2 * k(2) * x * y + k(3) * (r2 + 2 * x * x);
  const double yd = y * radial + k(2) * (r2 + 2 * y * y) + 2 * k(3) * x * y;
  return {K.fx * xd + K.cx, K.fy * yd + K.cy};
}

bool board_pose(const GreyImage& image, const Board& board, const Intrinsics& K,
                const std::vector<double>& dist, Pose& T_camera_board) {
  std::vector<Eigen::Vector2d> c;
  if (!find_board_corners(image, board, c)) return false;
  std::vector<cv::Point2f> corners;
  for (const auto& p : c)
    corners.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  cv::Mat rv, tv;
  if (!cv::solvePnP(board_points(board), corners, camera_matrix(K), dist_mat(dist), rv, tv))
    return false;
  T_camera_board = to_pose(rv, tv);
  return true;
}

Pose solve_eye_to_hand(const std::vector<Pose>& T_base_flange,
                       const std::vector<Pose>& T_camera_board) {
  check_pairs(T_base_flange, T_camera_board);
  std::vector<Pose> inv;
  for (const auto& T : T_base_flange) inv.push_back(T.inverse());
  std::vector<cv::Mat> Rg, tg, Rt, tt;
  split(inv, Rg, tg);
  split(T_camera_board, Rt, tt);
  cv::Mat R, t;
  cv::calibrateHandEye(Rg, tg, Rt, tt, R, t, cv::CALIB_HAND_EYE_PARK);
  return join(R, t);
}

Pose solve_eye_in_hand(const std::vector<Pose>& T_base_flange,
                       const std::vector<Pose>& T_camera_board) {
  check_pairs(T_base_flange, T_camera_board);
  std::vector<cv::Mat> Rg, tg, Rt, tt;
  split(T_base_flange, Rg, tg);
  split(T_camera_board, Rt, tt);
  cv::Mat R, t;
  cv::calibrateHandEye(Rg, tg, Rt, tt, R, t, cv::CALIB_HAND_EYE_PARK);
  return join(R, t);
}

void solve_robot_world_hand_eye(const std::vector<Pose>& T_base_flange,
                                const std::vector<Pose>& T_camera_board, Pose& T_base_camera,
                                Pose& T_flange_board) {
  check_pairs(T_base_flange, T_camera_board);
  // the fixed camera plays OpenCV's "world", the board on the flange its "camera"
  std::vector<Pose> world2cam, base2gripper;
  for (std::size_t i = 0; i < T_base_flange.size(); ++i) {
    world2cam.push_back(T_camera_board[i].inverse());
    base2gripper.push_back(T_base_flange[i].inverse());
  }
  std::vector<cv::Mat> Rw, tw, Rb, tb;
  split(world2cam, Rw, tw);
  split(base2gripper, Rb, tb);
  cv::Mat Rbw, tbw, Rgc, tgc;
  cv::calibrateRobotWorldHandEye(Rw, tw, Rb, tb, Rbw, tbw, Rgc, tgc,
                                 cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH);
  T_base_camera = join(Rbw, tbw).inverse();
  T_flange_board = join(Rgc, tgc).inverse();
}

Pose solve_extrinsics_pnp(const std::vector<Eigen::Vector3d>& points_base,
                          const std::vector<Eigen::Vector2d>& pixels, const Intrinsics& K,
                          const std::vector<double>& dist) {
  if (points_base.size() != pixels.size() || points_base.size() < 4)
    throw Error("PnP: need >= 4 matching points");
  std::vector<cv::Point3d> P;
  std::vector<cv::Point2d> p;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    P.emplace_back(points_base[i].x(), points_base[i].y(), points_base[i].z());
    p.emplace_back(pixels[i].x(), pixels[i].y());
  }
  cv::Mat rv, tv;
  if (!cv::solvePnP(P, p, camera_matrix(K), dist_mat(dist), rv, tv, false, cv::SOLVEPNP_ITERATIVE))
    throw Error("PnP failed");
  return to_pose(rv, tv).inverse();  // solvePnP gives T_camera_base
}

void save_intrinsics_yaml(const std::string& path, const IntrinsicsCalibration& cal) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw Error(path + ": cannot write");
  fs << "image_width" << cal.K.width << "image_height" << cal.K.height;
  fs << "camera_matrix" << camera_matrix(cal.K) << "distortion_coefficients" << dist_mat(cal.dist);
  fs << "rms" << cal.rms_px << "images_used" << static_cast<int>(cal.images_used.size());
}

namespace {
// A matrix node's declared size, checked before OpenCV allocates it: a corrupt header (rows or
// cols in the billions) would otherwise allocate gigabytes before any data is read.
void check_matrix_size(const cv::FileNode& n, const std::string& path, const std::string& key) {
  if (n.empty() || !n.isMap()) return;  // absent or not a matrix: the callers' checks report it
  for (const char* dim : {"rows", "cols"}) {
    const cv::FileNode d = n[dim];
    if (!d.empty() && (!d.isInt() || static_cast<int>(d) < 0 || static_cast<int>(d) > 64))
      throw Error(path + ": " + key + ": " + dim + " is not a matrix size in 0..64");
  }
}
}  // namespace

namespace {
// The guard in front of OpenCV 4.6's FileStorage reader, which does not return on some malformed
// files (tests/fuzz/regression/calibration/opencv_yaml_parser_hang.yaml: after its first
// document the parser's loop meets a '-' that starts no "---" and never moves on). What reaches
// OpenCV is the shape `save_*_yaml` writes: the header "%YAML:1.0" (or "%YAML 1.0"), at most one
// "---" right after it, then top-level `name: value` lines at column 0 and indented lines below
// them; printable text only; one YAML document that the project's YAML reader (yaml-cpp) parses
// as a map. XML and JSON FileStorage files are refused (the calibration files are YAML).
constexpr std::size_t kMaxCalibrationFileBytes = 1 << 20;

void check_calibration_yaml(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(path + ": calibration file not found");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path + ": cannot read the calibration file");
  if (size > kMaxCalibrationFileBytes)
    throw Error(path + ": " + std::to_string(size) + " bytes, not a calibration file (at most " +
                std::to_string(kMaxCalibrationFileBytes) + ")");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the calibration file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  auto refuse = [&](std::size_t line, const std::string& why) {
    throw Error(path + ": line " + std::to_string(line) +
                ": not an OpenCV FileStorage YAML calibration file (" + why + ")");
  };
  std::size_t line_no = 0, begin = 0;
  bool seen_key = false;
  int flow_depth = 0;
  std::string body;  // the text after the header line, for the YAML reader
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(begin, end - begin);
    if (line_no == 0) body = text.substr(std::min(end + 1, text.size()));
    begin = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (const char c : line) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && c != '\t') || u == 0x7f) refuse(line_no, "a control character");
    }
    if (line_no == 1) {
      if (line != "%YAML:1.0" && line != "%YAML 1.0") refuse(1, "the first line is not %YAML:1.0");
      continue;
    }
    if (line_no == 2 && line.find_last_not_of(" \t") == 2 && line.compare(0, 3, "---") == 0)
      continue;
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;  // blank or a comment
    if (first > 0 && !seen_key) refuse(line_no, "an indented line before the first key");
    // inside an open flow sequence (a matrix's data: [ ... ] over several lines) a line is
    // values; otherwise a key line: a name, a colon, then nothing or a space and the value,
    // at column 0 (a field) or indented (a matrix's rows, cols, dt, data)
    if (flow_depth == 0) {
      std::size_t k = first;
      while (k < line.size() && (std::isalnum(static_cast<unsigned char>(line[k])) ||
                                 line[k] == '_' || line[k] == '-' || line[k] == '.'))
        ++k;
      if (k == first ||
          !(std::isalpha(static_cast<unsigned char>(line[first])) || line[first] == '_') ||
          k >= line.size() || line[k] != ':' || (k + 1 < line.size() && line[k + 1] != ' '))
        refuse(line_no, "expected a 'name: value' line");
    }
    for (const char c : line) {
      if (c == '[' || c == '{') ++flow_depth;
      if ((c == ']' || c == '}') && --flow_depth < 0) refuse(line_no, "an unbalanced bracket");
    }
    seen_key = true;
  }
  if (flow_depth != 0) refuse(line_no, "an unclosed bracket");
  if (!seen_key) refuse(line_no, "no field");
  const ConfigNode root = ConfigNode::load_string(body, path);  // names the file, line and column
  if (!root.is_map()) throw Error(path + ": not a map of calibration fields");
}
}  // namespace

IntrinsicsCalibration load_intrinsics_yaml(const std::string& path) {
  check_calibration_yaml(path);
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw Error(path + ": not a FileStorage file: " + e.what());
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {  // OpenCV's parser can throw std:: errors too
    throw Error(path + ": not a valid OpenCV FileStorage YAML file (" + e.what() + ")");
  }
  if (!fs.isOpened()) throw Error(path + ": cannot open");
  IntrinsicsCalibration cal;
  try {
    cv::Mat K, D;
    check_matrix_size(fs["camera_matrix"], path, "camera_matrix");
    check_matrix_size(fs["distortion_coefficients"], path, "distortion_coefficients");
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    if (K.rows != 3 || K.cols != 3 || K.channels() != 1)
      throw Error(path + ": camera_matrix: missing or not 3x3");
    // read as doubles whatever the stored type (dt: f or i would be misread, and overrun D)
    K.convertTo(K, CV_64F);
    if (!D.empty()) D.reshape(1, 1).convertTo(D, CV_64F);
    cal.K.fx = K.at<double>(0, 0);
    cal.K.fy = K.at<double>(1, 1);
    cal.K.cx = K.at<double>(0, 2);
    cal.K.cy = K.at<double>(1, 2);
    fs["image_width"] >> cal.K.width;
    fs["image_height"] >> cal.K.height;
    for (int i = 0; i < static_cast<int>(D.total()); ++i) cal.dist.push_back(D.at<double>(i));
    fs["rms"] >> cal.rms_px;
  } catch (const cv::Exception& e) {
    throw Error(path + ": not a valid intrinsics file (" + e.msg + ")");
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {  // OpenCV's parser can throw std:: errors too
    throw Error(path + ": not a valid OpenCV FileStorage YAML file (" + e.what() + ")");
  }
  return cal;
}

void save_pose_yaml(const std::string& path, const std::string& name, const Pose& T) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw Error(path + ": cannot write");
  cv::Mat M;
  const Eigen::Matrix4d m = T.matrix();
  cv::eigen2cv(m, M);
  fs << name << M;
}

Pose load_pose_yaml(const std::string& path, const std::string& name) {
  check_calibration_yaml(path);
  Eigen::Matrix4d m;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) throw Error(path + ": cannot open");
    cv::Mat M;
    check_matrix_size(fs[name], path, name);
    fs[name] >> M;
    if (M.rows != 4 || M.cols != 4 || M.channels() != 1)
      throw Error(path + ": " + name + ": missing or not a 4x4 matrix");
    cv::cv2eigen(M, m);
  } catch (const cv::Exception& e) {
    throw Error(path + ": not a valid OpenCV FileStorage YAML file (" + e.msg + ")");
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {  // OpenCV's parser can throw std:: errors too
    throw Error(path + ": not a valid OpenCV FileStorage YAML file (" + e.what() + ")");
  }
  Pose T = Pose::Identity();
  T.matrix() = m;
  return T;
}

void save_extrinsics_yaml(const std::string& path, const ExtrinsicsFile& e) {
  if (e.parent != "base" && e.parent != "flange")
    throw Error(path + ": parent '" + e.parent + "' is not base or flange");
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw Error(path + ": cannot write");
  cv::Mat M;
  const Eigen::Matrix4d m = e.T_parent_camera.matrix();
  cv::eigen2cv(m, M);
  fs << "camera" << e.camera << "parent" << e.parent << ("T_" + e.parent + "_camera") << M
     << "rms_px" << e.rms_px << "views" << e.views;
}

ExtrinsicsFile load_extrinsics_yaml(const std::string& path) {
  check_calibration_yaml(path);
  ExtrinsicsFile e;
  cv::Mat M;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) throw Error(path + ": cannot open as OpenCV FileStorage YAML");
    if (fs["parent"].empty() || !fs["parent"].isString())
      throw Error(path + ": parent: missing (base or flange)");
    fs["parent"] >> e.parent;
    if (e.parent != "base" && e.parent != "flange")
      throw Error(path + ": parent: '" + e.parent + "' is not base or flange");
    if (!fs["camera"].empty()) fs["camera"] >> e.camera;
    const std::string key = "T_" + e.parent + "_camera";
    if (fs[key].empty()) throw Error(path + ": " + key + ": missing");
    check_matrix_size(fs[key], path, key);
    fs[key] >> M;
    if (!fs["rms_px"].empty()) fs["rms_px"] >> e.rms_px;
    if (!fs["views"].empty()) fs["views"] >> e.views;
    if (M.rows != 4 || M.cols != 4) throw Error(path + ": " + key + ": not a 4x4 matrix");
  } catch (const cv::Exception& x) {
    throw Error(path + ": not a valid OpenCV FileStorage YAML file (" + x.msg + ")");
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {  // OpenCV's parser can throw std:: errors too
    throw Error(path + ": not a valid OpenCV FileStorage YAML file (" + e.what() + ")");
  }
  Eigen::Matrix4d m;
  M.convertTo(M, CV_64F);
  cv::cv2eigen(M, m);
  const std::string key = "T_" + e.parent + "_camera";
  if (!m.allFinite()) throw Error(path + ": " + key + ": not finite");
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw Error(path + ": " + key + ": last row is not 0 0 0 1");
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0)
    throw Error(path + ": " + key + ": the rotation is not orthonormal with det +1");
  e.T_parent_camera.matrix() = m;
  return e;
}

}  // namespace trackpick::perception
