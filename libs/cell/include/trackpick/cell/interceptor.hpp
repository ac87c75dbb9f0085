#pragma once
/// @file Interception strategies as plug-ins. A tracking task (eye to hand, eye in hand) drives an
/// `Interceptor` chosen by name (`--strategy`, TrackingCellConfig::strategy): it turns the part's
/// estimate and the tool's state into the tracking skill's target every application cycle. A new
/// strategy is one class and one line in the registry (interceptor.cpp); the tasks name none.
#include <memory>
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/tracking/interception.hpp"
#include "trackpick/tracking/types.hpp"

namespace trackpick::cell {

/// What a strategy is built from: the belt with this part's window, and the parameters of each
/// strategy as the task set them up for this part (hover height, tool limits, close time...).
struct InterceptorSetup {
  tracking::BeltFrame belt;
  tracking::RendezvousParams rendezvous;
  tracking::ThesisParams thesis;
};

class Interceptor {
 public:
  virtual ~Interceptor() = default;
  virtual const char* name() const noexcept = 0;
  /// Whether the strategy descends from a hover over the grasp whose height the task chooses
  /// (start()'s `hover_m`: the rendezvous), or moves to its own start (the thesis's strike).
  virtual bool descends_from_hover() const noexcept = 0;
  /// Begin on the part whose grasp is `T_part_tool` (part frame) at cell time `t` [s]; the
  /// descent starts from `hover_m` over the grasp where the strategy descends from a hover.
  virtual void start(const Pose& T_part_tool, double t, double hover_m) = 0;
  /// One application cycle: the target of the tracking skill from the part's estimate and the
  /// tool. `part_gone`: the part left its window (the strategy gives up unless the fingers
  /// already close on it).
  virtual tracking::InterceptStatus update(const tracking::PartEstimate& part,
                                           const tracking::ToolState& tool, double t,
                                           tracking::MotionTarget& target, bool part_gone) = 0;
  /// Give up (the task's own reason); the next update() retreats.
  virtual void abort() = 0;
  /// Why the strategy gave up (after an aborted update()).
  virtual std::string abort_detail() const = 0;
  /// The thesis interceptor while it has the arm (the phase labels and the speed peak's record),
  /// else null.
  virtual const tracking::ThesisInterceptor* thesis() const noexcept { return nullptr; }
};

/// What a strategy is before any part (the registry's entry beside its factory).
struct InterceptorTraits {
  const char* name = "";
  /// How far along the belt ahead of the part the arm waits for it [m] at belt speed `v_belt`
  /// [m/s], given the wait's time lead [s] and the tool's acceleration [m/s²]: the rendezvous
  /// meets the part under a waiting hand; the thesis follows from over it (0).
  double (*wait_lead)(double v_belt, double lead_s, double a_tool) noexcept = nullptr;
  double wait_lead_m(double v_belt, double lead_s, double a_tool) const noexcept {
    return wait_lead(v_belt, lead_s, a_tool);
  }
};

/// The registered strategy names, in registry order ("thesis", "rendezvous").
std::vector<std::string> interceptor_names();
/// Whether `name` is a registered strategy.
bool is_interceptor(const std::string& name);
/// The traits of the strategy `name` (no strategy is built). @throws Error naming the registered
/// ones when `name` is none of them (the check of a configured strategy name).
const InterceptorTraits& interceptor_traits(const std::string& name);
/// The strategy `name`, set up for one part. @throws Error naming the registered ones otherwise.
std::unique_ptr<Interceptor> make_interceptor(const std::string& name, const InterceptorSetup& s);

}  // namespace trackpick::cell
