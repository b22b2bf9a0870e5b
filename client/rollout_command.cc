// `mcsweep rollout`: steps an environment from a given state with given actions, printing the
// state after every step with full precision, so anyone can check our physics against Gymnasium.
#include <cstdio>
#include <ostream>
#include <vector>

#include "client/commands.h"
#include "common/text.h"
#include "worker/mountain_car.h"

namespace mcsweep {
namespace {

std::string Row(size_t step, const std::string& action, const CarState& s, const StepResult& r) {
  return std::to_string(step) + "," + action + "," + FormatDouble17(s.position) + "," +
         FormatDouble17(s.velocity) + "," + FormatDouble17(r.reward) + "," +
         (r.terminated ? "1" : "0") + "\n";
}

}  // namespace

int RunRollout(const RolloutOptions& options, std::ostream& out, std::ostream& err) {
  const bool discrete = options.env == MountainCar::kName;
  if (!discrete && options.env != MountainCarContinuous::kName) {
    err << "mcsweep rollout: --env: unknown environment '" << options.env << "'; expected "
        << MountainCar::kName << " or " << MountainCarContinuous::kName << "\n";
    return 2;
  }
  const auto position = ParseDouble(options.position);
  if (!position || *position < MountainCarBounds::kMinPosition ||
      *position > MountainCarBounds::kMaxPosition) {
    err << "mcsweep rollout: --position: expected a real number in [-1.2, 0.6], got '"
        << options.position << "'\n";
    return 2;
  }
  const auto velocity = ParseDouble(options.velocity);
  if (!velocity || *velocity < -MountainCarBounds::kMaxSpeed ||
      *velocity > MountainCarBounds::kMaxSpeed) {
    err << "mcsweep rollout: --velocity: expected a real number in [-0.07, 0.07], got '"
        << options.velocity << "'\n";
    return 2;
  }

  // Parse every action before stepping, so bad input prints nothing but the error.
  const std::vector<std::string> fields = Split(options.actions, ',');
  std::vector<double> actions;
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::string_view field = Trim(fields[i]);
    if (discrete) {
      const auto a = ParseInt(field);
      if (!a || *a < 0 || *a >= MountainCar::kNumActions) {
        err << "mcsweep rollout: --actions: action " << i + 1 << " is '" << field
            << "'; MountainCar-v0's actions are 0 (push left), 1 (no push), 2 (push right)\n";
        return 2;
      }
      actions.push_back(static_cast<double>(*a));
    } else {
      const auto a = ParseDouble(field);
      if (!a) {
        err << "mcsweep rollout: --actions: action " << i + 1 << " is '" << field
            << "'; MountainCarContinuous-v0 takes finite real forces (clipped to [-1, 1])\n";
        return 2;
      }
      actions.push_back(*a);
    }
  }

  out << "step,action,position,velocity,reward,terminated\n";
  const CarState start{*position, *velocity};
  MountainCar car;
  MountainCarContinuous continuous;
  car.set_state(start);
  continuous.set_state(start);
  for (size_t i = 0; i < actions.size(); ++i) {
    StepResult r;
    if (discrete) {
      r = car.Step(static_cast<int>(actions[i]));
      out << Row(i + 1, std::to_string(static_cast<int>(actions[i])), car.state(), r);
    } else {
      r = continuous.Step(actions[i]);
      out << Row(i + 1, FormatDouble(actions[i]), continuous.state(), r);
    }
    if (r.terminated) break;
  }
  return 0;
}

}  // namespace mcsweep
