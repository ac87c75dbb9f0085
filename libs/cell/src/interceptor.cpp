#include "trackpick/cell/interceptor.hpp"

#include <functional>
#include <utility>

#include "trackpick/common/error.hpp"

namespace trackpick::cell {

namespace {

/// Ours: the target is the predicted grasp with the belt velocity, refreshed every cycle
/// (tracking::RendezvousPlanner); the arm waits ahead of the part so it arrives under the hand.
class RendezvousInterceptor final : public Interceptor {
 public:
  explicit RendezvousInterceptor(const InterceptorSetup& s) : planner_(s.rendezvous, s.belt) {}
  const char* name() const noexcept override { return "rendezvous"; }
  bool descends_from_hover() const noexcept override { return true; }
  static double wait_lead(double v_belt, double lead_s, double a_tool) noexcept {
    // the wait plus the tool's v²/2a to take up the belt speed: the part arrives under the hand
    // while the tool speeds up, so the intercept needs no catch-up from behind
    return v_belt * lead_s + (a_tool > 0 ? v_belt * v_belt / (2.0 * a_tool) : 0.0);
  }
  void start(const Pose& T_part_tool, double t, double hover_m) override {
    planner_.set_hover_height(hover_m);
    planner_.start(T_part_tool, t);
  }
  tracking::InterceptStatus update(const tracking::PartEstimate& part,
                                   const tracking::ToolState& tool, double t,
                                   tracking::MotionTarget& target, bool part_gone) override {
    if (part_gone && !closed_) planner_.abort();
    const tracking::InterceptStatus st = planner_.update(part, tool, t, target);
    if (target.close_gripper) closed_ = true;
    return st;
  }
  void abort() override { planner_.abort(); }
  std::string abort_detail() const override {
    return "the rendezvous is not feasible inside the window";
  }

 private:
  tracking::RendezvousPlanner planner_;
  bool closed_ = false;  // the fingers were commanded to close
};

/// The thesis's (§7.2, Fig. 7.8): follow over the part; one prediction at the strike coordinate,
/// the fast move to it, the close moving with the part, the lift straight up
/// (tracking::ThesisInterceptor).
class ThesisStrikeInterceptor final : public Interceptor {
 public:
  explicit ThesisStrikeInterceptor(const InterceptorSetup& s) : thesis_(s.thesis, s.belt) {}
  const char* name() const noexcept override { return "thesis"; }
  bool descends_from_hover() const noexcept override { return false; }
  static double wait_lead(double, double, double) noexcept { return 0.0; }
  void start(const Pose& T_part_tool, double, double) override {
    thesis_.start(T_part_tool);
    started_ = true;
  }
  tracking::InterceptStatus update(const tracking::PartEstimate& part,
                                   const tracking::ToolState& tool, double t,
                                   tracking::MotionTarget& target, bool part_gone) override {
    if (aborted_ || (part_gone && !thesis_.closing())) {
      aborted_ = true;
      return tracking::InterceptStatus::kAborted;
    }
    return thesis_.update(part, tool, t, target);
  }
  void abort() override { aborted_ = true; }
  std::string abort_detail() const override {
    return *thesis_.abort_reason() ? thesis_.abort_reason() : "aborted";
  }
  const tracking::ThesisInterceptor* thesis() const noexcept override {
    return started_ ? &thesis_ : nullptr;
  }

 private:
  tracking::ThesisInterceptor thesis_;
  bool started_ = false;
  bool aborted_ = false;
};

using Factory = std::function<std::unique_ptr<Interceptor>(const InterceptorSetup&)>;

template <class T>
std::unique_ptr<Interceptor> make(const InterceptorSetup& s) {
  return std::make_unique<T>(s);
}

struct Entry {
  InterceptorTraits traits;
  Factory factory;
};

// the registry: one line per strategy
const std::vector<Entry>& registry() {
  static const std::vector<Entry> r = {
      {{"thesis", &ThesisStrikeInterceptor::wait_lead}, make<ThesisStrikeInterceptor>},
      {{"rendezvous", &RendezvousInterceptor::wait_lead}, make<RendezvousInterceptor>},
  };
  return r;
}

const Entry* find(const std::string& name) {
  for (const Entry& e : registry())
    if (name == e.traits.name) return &e;
  return nullptr;
}

const Entry& entry(const std::string& name) {
  if (const Entry* e = find(name)) return *e;
  std::string valid;
  for (const auto& n : interceptor_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw Error("unknown interception strategy '" + name + "' (valid: " + valid + ")");
}

}  // namespace

std::vector<std::string> interceptor_names() {
  std::vector<std::string> out;
  for (const Entry& e : registry()) out.emplace_back(e.traits.name);
  return out;
}

bool is_interceptor(const std::string& name) { return find(name) != nullptr; }

const InterceptorTraits& interceptor_traits(const std::string& name) { return entry(name).traits; }

std::unique_ptr<Interceptor> make_interceptor(const std::string& name, const InterceptorSetup& s) {
  return entry(name).factory(s);
}

}  // namespace trackpick::cell
