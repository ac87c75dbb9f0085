// The cell's grasp check after every grasp (see grasp_check.hpp).
#include "trackpick/cell/grasp_check.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>

#include "trackpick/cell/camera_wait.hpp"
#include "trackpick/cell/cell_recording.hpp"
#include "trackpick/cell/grasp_verifier.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/verifier_types.hpp"

namespace trackpick::cell {

namespace {

// the grasp check as the sequence ticks it; its verdict into the recording's /grasp/verdict
// once made
class RecordedCheck final : public CellTask {
 public:
  RecordedCheck(std::unique_ptr<CellTask> check, CellBackend& backend, const PostPickContext& ctx,
                PostPickCheck& verdict)
      : check_(std::move(check)), backend_(backend), ctx_(ctx), verdict_(verdict) {}

 private:
  Step step() override {
    if (check_) {
      const double wait = check_->tick();
      if (!check_->finished()) return Step::wait(wait);
    }
    record_grasp_verdict(backend_, ctx_, verdict_);
    return Step::done();
  }
  std::unique_ptr<CellTask> check_;
  CellBackend& backend_;
  PostPickContext ctx_;
  PostPickCheck& verdict_;
};
constexpr double kDeg = M_PI / 180.0;
}  // namespace

GraspChecker::GraspChecker(CellBackend& backend, grasp::GraspVerifier verifier,
                           std::optional<grasp::SkewEstimator> skew, GraspCheckConfig config)
    : backend_(backend),
      verifier_(std::move(verifier)),
      skew_(std::move(skew)),
      hog_(verifier_.model().hog_layout()),
      config_(std::move(config)) {
  // the webcam looks only after a grasp (saves rendering in the sim, bandwidth on a real cell)
  if (backend_.webcam().active()) (void)backend_.webcam().deactivate();
  if (!config_.frame_dir.empty()) std::filesystem::create_directories(config_.frame_dir);
}

namespace {
// yaw of `T` about its own z axis (rotation part only) [rad]
double yaw_about_z(const Pose& T) {
  const Eigen::Vector3d x = T.linear().col(0);
  return std::atan2(x.y(), x.x());
}
}  // namespace

Pose GraspChecker::revise(const PostPickContext& ctx) const {
  if (!config_.apply_revisions || ctx.stable_pose < 0) return ctx.T_base_tool_planned;
  const tracking::RevisionKey key{ctx.type, ctx.stable_pose};
  if (revisions_.average(key).count == 0) return ctx.T_base_tool_planned;
  const Pose T_part_tool = ctx.T_base_part.inverse() * ctx.T_base_tool_planned;
  return ctx.T_base_part * revisions_.apply(key, T_part_tool);
}

void GraspChecker::record_revision(const PostPickContext& ctx, double residual_rad) {
  if (ctx.stable_pose < 0 || !std::isfinite(residual_rad)) return;
  // the grasp that would have held the part as taught: the tool as it grasped, turned by the
  // skew it left (the part sits turned by s about the tool axis, so T_tool Rz(s) holds it
  // straight); relative to the taught grasp, so that the average over all past grasps of the
  // type and pose is the revision to apply (a verified correct grasp adds the one in force)
  const Pose held_right =
      ctx.T_base_tool_planned * Eigen::AngleAxisd(residual_rad, Eigen::Vector3d::UnitZ());
  revisions_.add(
      {ctx.type, ctx.stable_pose},
      tracking::revision_from_grasp(ctx.T_base_part, ctx.T_base_tool_taught, held_right));
  if (!config_.revision_db_path.empty()) {
    try {
      revisions_.save(config_.revision_db_path);
    } catch (const Error& e) {
      spdlog::warn("revision database: {}", e.what());
    }
  }
}

bool GraspChecker::begin_check(const PostPickContext& ctx, PostPickCheck& c) {
  c = PostPickCheck{};
  // a grasp the verifier never saw (no classifier for the type's pose): its verdict would be a
  // guess
  bool known = verifier_.model().knows(ctx.type, ctx.stable_pose);
  if (known && !config_.verified_poses.empty()) {
    const auto it = std::find_if(config_.verified_poses.begin(), config_.verified_poses.end(),
                                 [&](const auto& v) { return v.first == ctx.type; });
    known = it != config_.verified_poses.end() &&
            std::find(it->second.begin(), it->second.end(), ctx.stable_pose) != it->second.end();
  }
  if (!known) {
    c.verdict = "not verified";
    return false;
  }
  c.revision_yaw_rad = yaw_about_z(ctx.T_base_tool_taught.inverse() * ctx.T_base_tool_planned);
  ++looks_;
  return true;
}

class GraspChecker::CheckTask final : public CellTask {
 public:
  CheckTask(GraspChecker& checker, const PostPickContext& ctx, PostPickCheck& check)
      : k_(checker), ctx_(ctx), c_(check) {}

 private:
  enum class S : std::uint8_t { begin, settle, frame };
  Step step() override {
    CellBackend& b = k_.backend_;
    switch (s_) {
      case S::begin:
        if (!k_.begin_check(ctx_, c_)) return Step::done();
        s_ = S::settle;
        return Step::wait(k_.config_.settle_s);  // the part stops swinging
      case S::settle:
        if (!wait_.start(b, b.webcam(), k_.config_.frame_timeout_s)) return no_frame();
        s_ = S::frame;
        return Step::next();
      case S::frame:
        if (!wait_.poll(b, b.webcam(), k_.frame_)) return Step::wait(wait_.period_s());
        if (!wait_.got()) return no_frame();
        k_.classify(ctx_, c_);
        return Step::done();
    }
    return Step::done();
  }
  Step no_frame() {
    c_.verdict = "no webcam frame";
    return Step::done();  // placed unverified
  }
  GraspChecker& k_;
  PostPickContext ctx_;
  PostPickCheck& c_;
  S s_ = S::begin;
  FreshFrameWait wait_;
};

std::unique_ptr<CellTask> GraspChecker::check_task(const PostPickContext& ctx,
                                                   PostPickCheck& check) {
  return std::make_unique<CheckTask>(*this, ctx, check);
}

PostPickCheck GraspChecker::operator()(const PostPickContext& ctx) {
  PostPickCheck c;
  const std::unique_ptr<CellTask> task = check_task(ctx, c);
  CellRuntime(backend_).run(*task);
  return c;
}

void GraspChecker::classify(const PostPickContext& ctx, PostPickCheck& c) {
  const Stopwatch sw;
  grasp::GraspCheckResult result = grasp::GraspCheckResult::no_part;
  double outline_skew_deg = std::numeric_limits<double>::quiet_NaN();
  try {
    const grasp::ImageView view{frame_.rgb.data.data(), frame_.rgb.width, frame_.rgb.height, 3,
                                static_cast<std::size_t>(frame_.rgb.width) * 3};
    grasp::check_webcam_frame(view, "webcam frame");
    hog_.compute(view, descriptor_);
    const grasp::VerifierVerdict v =
        verifier_.model().classify_hog(descriptor_, ctx.type, ctx.stable_pose);
    result = static_cast<grasp::GraspCheckResult>(static_cast<int>(v.label));
    // a class with an outline estimator: the classifier says whether a part is held, the
    // outline's skew estimate how it is held (grasp::label_of)
    const grasp::SkewRegressor* r = skew_ ? skew_->find(ctx.type, ctx.stable_pose) : nullptr;
    if (result != grasp::GraspCheckResult::no_part && r && r->outline) {
      if (const std::optional<double> s =
              skew_->outline_estimate_deg(view, ctx.type, ctx.stable_pose)) {
        outline_skew_deg = *s;
        result = static_cast<grasp::GraspCheckResult>(static_cast<int>(grasp::label_of(*s, *r)));
      }
    }
  } catch (const Error& e) {
    spdlog::warn("grasp check: {}", e.what());
    c.verdict = "bad webcam frame";
    return;
  }
  c.verdict = grasp::to_string(result);
  const bool skewed =
      result == grasp::GraspCheckResult::skewed_cw || result == grasp::GraspCheckResult::skewed_ccw;
  if (skewed) {
    if (skew_ && skew_->find(ctx.type, ctx.stable_pose)) {
      double s = std::isfinite(outline_skew_deg)
                     ? outline_skew_deg
                     : skew_->estimate_deg(descriptor_, ctx.type, ctx.stable_pose);
      // the estimate must agree with the classifier's side; a contradicting one is not used
      if ((result == grasp::GraspCheckResult::skewed_cw) != (s > 0))
        s = std::numeric_limits<double>::quiet_NaN();
      c.skew_estimate_rad = s * kDeg;
    }
    if (std::isfinite(c.skew_estimate_rad) &&
        std::abs(c.skew_estimate_rad) <= config_.max_yaw_correction_deg * kDeg) {
      // the part sits turned by s about the tool axis: turning the tool by -s at the place pose
      // puts it where it was meant to go
      c.action = PostPickCheck::Action::place;
      c.place_yaw_correction_rad = -c.skew_estimate_rad;
    } else {
      c.action = PostPickCheck::Action::regrasp;
    }
    record_revision(ctx, c.skew_estimate_rad);  // thesis §6.3.2: per type and stable pose
  } else if (result == grasp::GraspCheckResult::correct) {
    record_revision(ctx, 0.0);
  }
  c.calculation_ms = sw.micros() * 1e-3;
  if (!config_.frame_dir.empty()) {
    grasp::Image8 img(frame_.rgb.width, frame_.rgb.height, 3);
    std::memcpy(img.pixels.data(), frame_.rgb.data.data(), frame_.rgb.data.size());
    const std::string file = (std::filesystem::path(config_.frame_dir) /
                              fmt::format("grasp_{:03d}_{}_{}.png", looks_, ctx.type, c.verdict))
                                 .string();
    try {
      grasp::save_image(file, img);
    } catch (const Error& e) {
      spdlog::warn("grasp check: {}", e.what());
    }
  }
}

GraspChecker make_grasp_checker(CellBackend& backend, GraspCheckConfig config,
                                const std::string& model_path) {
  const std::string model = model_path.empty() ? default_grasp_verifier_path() : model_path;
  grasp::GraspVerifier verifier = load_grasp_verifier(model);
  std::optional<grasp::SkewEstimator> skew;
  const std::string skew_path = grasp::skew_estimator_path(model);
  if (std::filesystem::exists(skew_path))
    skew = grasp::SkewEstimator::load(skew_path);
  else
    spdlog::warn("no skew estimator {}: skewed grasps are re-grasped, not turned", skew_path);
  return GraspChecker(backend, std::move(verifier), std::move(skew), std::move(config));
}

std::unique_ptr<GraspChecker> install_grasp_check(CellBackend& backend,
                                                  const model::CellConfig& /*cell*/,
                                                  PickPlace& pick_place, const RunOptions& o,
                                                  GraspCheckConfig gc) {
  if (o.grasp_yaw_error_deg > 0) {
    auto rng = std::make_shared<std::mt19937_64>(o.seed ^ 0x5EE3A11ull);
    const double max_rad = o.grasp_yaw_error_deg * kDeg;
    pick_place.set_grasp_yaw_error([rng, max_rad](const std::string&) {
      return std::uniform_real_distribution<double>(-max_rad, max_rad)(*rng);
    });
  }
  if (!o.verify_grasps) return nullptr;
  if (o.max_yaw_correction_deg) gc.max_yaw_correction_deg = *o.max_yaw_correction_deg;
  gc.revision_db_path = (std::filesystem::path(o.out_dir) / "revisions.json").string();
  if (o.webcam_frames) gc.frame_dir = (std::filesystem::path(o.out_dir) / "webcam").string();
  auto checker = std::make_unique<GraspChecker>(make_grasp_checker(backend, gc, o.verifier_model));
  GraspChecker* raw = checker.get();
  pick_place.set_post_pick_task([raw, &backend](const PostPickContext& ctx,
                                                PostPickCheck& check) -> std::unique_ptr<CellTask> {
    return std::make_unique<RecordedCheck>(raw->check_task(ctx, check), backend, ctx, check);
  });
  pick_place.set_grasp_revision([raw](const PostPickContext& ctx) { return raw->revise(ctx); });
  return checker;
}

void record_grasp_check(const PickOutcome& out, PartRecord& rec, RunSummary& summary) {
  const PostPickCheck& c = out.check;
  if (c.verdict.empty()) return;
  rec.verification += (rec.verification.empty() ? "" : ", ") + c.verdict;
  if (std::abs(c.revision_yaw_rad) > 0.05 * kDeg)
    rec.verification += fmt::format(" (grasp revised {:+.1f} deg)", c.revision_yaw_rad / kDeg);
  if (c.verdict == "correct") ++summary.verified_correct;
  if (c.verdict == "skewed_cw" || c.verdict == "skewed_ccw") {
    ++summary.verified_skewed;
    if (std::isfinite(c.skew_estimate_rad)) rec.verification_skew_deg = c.skew_estimate_rad / kDeg;
  }
  if (c.corrected) {
    ++summary.corrected;
    rec.corrected = true;
  }
  if (c.verdict == "no webcam frame" || c.verdict == "bad webcam frame")
    ++summary.failures[FailureCause::no_webcam_frame];
}

}  // namespace trackpick::cell
