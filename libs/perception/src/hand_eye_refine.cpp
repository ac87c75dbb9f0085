// Hand-eye refinement by reprojection: Levenberg-Marquardt over the two unknown poses.
#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/calibration.hpp"

namespace trackpick::perception {
namespace {

// pose perturbed on the left by a twist (rotation vector, translation)
Pose perturb(const Pose& T, const Eigen::Matrix<double, 6, 1>& d) {
  Pose D = Pose::Identity();
  const double a = d.head<3>().norm();
  if (a > 0) D.linear() = Eigen::AngleAxisd(a, d.head<3>() / a).toRotationMatrix();
  D.translation() = d.tail<3>();
  return D * T;
}

}  // namespace

double refine_hand_eye(const std::vector<Pose>& M,
                       const std::vector<std::vector<Eigen::Vector2d>>& corners, const Board& board,
                       const Intrinsics& K, const std::vector<double>& dist, Pose& A, Pose& B) {
  if (M.size() != corners.size())
    throw Error("hand-eye refinement: " + std::to_string(M.size()) + " poses but " +
                std::to_string(corners.size()) + " corner sets");
  if (M.size() < 3)
    throw Error("hand-eye refinement: need at least 3 views, got " + std::to_string(M.size()));
  const std::vector<Eigen::Vector3d> P = board_corner_points(board);
  for (const auto& c : corners)
    if (c.size() != P.size())
      throw Error("hand-eye refinement: a view has " + std::to_string(c.size()) +
                  " corners, the board " + std::to_string(P.size()));
  const std::size_t n_res = 2 * P.size() * M.size();
  auto residuals = [&](const Pose& a, const Pose& b, Eigen::VectorXd& r) {
    r.resize(static_cast<Eigen::Index>(n_res));
    const Pose a_inv = a.inverse();
    Eigen::Index k = 0;
    for (std::size_t i = 0; i < M.size(); ++i) {
      const Pose T = a_inv * M[i] * b;
      for (std::size_t j = 0; j < P.size(); ++j) {
        const Eigen::Vector3d p = T * P[j];
        const Eigen::Vector2d e = p.z() > 1e-6
                                      ? Eigen::Vector2d(project_point(K, dist, p) - corners[i][j])
                                      : Eigen::Vector2d(1e3, 1e3);
        r[k++] = e.x();
        r[k++] = e.y();
      }
    }
  };
  Eigen::VectorXd r, r_try, r_step;
  residuals(A, B, r);
  double cost = r.squaredNorm(), lambda = 1e-3;
  Eigen::MatrixXd J(static_cast<Eigen::Index>(n_res), 12);
  for (int it = 0; it < 50; ++it) {
    // numeric Jacobian (central differences; 12 unknowns, a few thousand residuals)
    for (int c = 0; c < 12; ++c) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      const double h = 1e-6;
      d[c % 6] = h;
      Eigen::VectorXd rp, rm;
      if (c < 6) {
        residuals(perturb(A, d), B, rp);
        residuals(perturb(A, -d), B, rm);
      } else {
        residuals(A, perturb(B, d), rp);
        residuals(A, perturb(B, -d), rm);
      }
      J.col(c) = (rp - rm) / (2 * h);
    }
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd Hd = H;
      Hd.diagonal() *= 1 + lambda;
      const Eigen::VectorXd step = -Hd.ldlt().solve(g);
      const Pose A_try = perturb(A, step.head<6>()), B_try = perturb(B, step.tail<6>());
      residuals(A_try, B_try, r_try);
      const double c_try = r_try.squaredNorm();
      if (c_try < cost) {
        const double gain = cost - c_try;
        A = A_try;
        B = B_try;
        r = r_try;
        cost = c_try;
        lambda = std::max(lambda / 10, 1e-9);
        improved = true;
        if (gain < 1e-12 * (1 + cost)) return std::sqrt(cost / static_cast<double>(n_res / 2));
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return std::sqrt(cost / static_cast<double>(n_res / 2));
}

}  // namespace trackpick::perception
