// `mcsweep rollout`: steps an environment from a given state with given actions, printing the
// state after every step with full precision, so anyone can check our physics against Gymnasium.
#include <ostream>
#include <vector>

#include "client/command_util.h"
#include "client/tools/commands.h"
#include "common/text.h"
#include "worker/mountain_car.h"

namespace mcsweep {
namespace {

std::string Row(size_t step, const std::string& action, const CarState& s, const StepResult& r) {
  return std::to_string(step) + "," + action + "," + FormatDouble17(s.position) + "," +
         FormatDouble17(s.velocity) + "," + FormatDouble17(r.reward) + "," +
         (r.terminated ? "1" : "0") + "\n";
}

// The start state and the actions, checked before anything is printed.
struct Rollout {
  bool discrete = true;
  CarState start;
  std::vector<double> actions;
};

StatusOr<double> ParseAction(bool discrete, std::string_view field, size_t index) {
  const std::string which =
      "--actions: action " + std::to_string(index + 1) + " is '" + std::string(field) + "'; ";
  if (discrete) {
    const auto a = ParseInt(field);
    if (!a || *a < 0 || *a >= MountainCar::kNumActions) {
      return Status::InvalidArgument(
          which + "MountainCar-v0's actions are 0 (push left), 1 (no push), 2 (push right)");
    }
    return static_cast<double>(*a);
  }
  const auto a = ParseDouble(field);
  if (!a) {
    return Status::InvalidArgument(
        which + "MountainCarContinuous-v0 takes finite real forces (clipped to [-1, 1])");
  }
  return *a;
}

StatusOr<Rollout> CheckOptions(const RolloutOptions& options) {
  Rollout r;
  r.discrete = options.env == MountainCar::kName;
  if (!r.discrete && options.env != MountainCarContinuous::kName) {
    return Status::InvalidArgument("--env: unknown environment '" + options.env + "'; expected " +
                                   std::string(MountainCar::kName) + " or " +
                                   std::string(MountainCarContinuous::kName));
  }
  const auto position = ParseDouble(options.position);
  if (!position || *position < MountainCarBounds::kMinPosition ||
      *position > MountainCarBounds::kMaxPosition) {
    return Status::InvalidArgument("--position: expected a real number in [-1.2, 0.6], got '" +
                                   options.position + "'");
  }
  const auto velocity = ParseDouble(options.velocity);
  if (!velocity || *velocity < -MountainCarBounds::kMaxSpeed ||
      *velocity > MountainCarBounds::kMaxSpeed) {
    return Status::InvalidArgument("--velocity: expected a real number in [-0.07, 0.07], got '" +
                                   options.velocity + "'");
  }
  r.start = {*position, *velocity};
  const std::vector<std::string> fields = Split(options.actions, ',');
  for (size_t i = 0; i < fields.size(); ++i) {
    auto a = ParseAction(r.discrete, Trim(fields[i]), i);
    if (!a.ok()) return a.status();
    r.actions.push_back(*a);
  }
  return r;
}

}  // namespace

int RunRollout(const RolloutOptions& options, std::ostream& out, std::ostream& err) {
  auto rollout = CheckOptions(options);
  if (!rollout.ok()) return Fail(err, "rollout", rollout.status());
  out << "step,action,position,velocity,reward,terminated\n";
  MountainCar car;
  MountainCarContinuous continuous;
  car.set_state(rollout->start);
  continuous.set_state(rollout->start);
  for (size_t i = 0; i < rollout->actions.size(); ++i) {
    const double a = rollout->actions[i];
    StepResult r;
    if (rollout->discrete) {
      r = car.Step(static_cast<int>(a));
      out << Row(i + 1, std::to_string(static_cast<int>(a)), car.state(), r);
    } else {
      r = continuous.Step(a);
      out << Row(i + 1, FormatDouble(a), continuous.state(), r);
    }
    if (r.terminated) break;
  }
  return 0;
}

}  // namespace mcsweep
