// The `mcsweep` command line: parses arguments with CLI11 and hands each subcommand's options to
// its Run function (commands.h). Usage errors exit 2, like bad input.
#include <CLI/CLI.hpp>
#include <iostream>

#include "client/commands.h"
#include "common/params.h"
#include "worker/trainer.h"

namespace {

// The parameter table printed under `mcsweep train --help`.
std::string TrainerParamsHelp() {
  std::string text = "\nAlgorithms and their parameters (--set key=value):\n";
  for (const mcsweep::TrainerInfo& info : mcsweep::Trainers()) {
    text += "  " + info.name + " on " + info.environment + ": " + info.summary + "\n";
    for (const mcsweep::ParamSpec& p : info.params) {
      std::string line = "    " + p.name;
      line.resize(std::max<size_t>(line.size() + 1, 22), ' ');
      line += "default " + mcsweep::FormatParamValue(p.default_value) + "; " + p.Allowed() +
              "; " + p.help + "\n";
      text += line;
    }
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mcsweep: hyperparameter sweeps of Q-learning, DQN and A2C on Mountain Car"};
  app.require_subcommand(1);

  mcsweep::TrainOptions train;
  CLI::App* train_cmd = app.add_subcommand("train", "one training run, no database; CSV out");
  train_cmd->add_option("--algo", train.algo, "algorithm: qlearning, dqn or a2c")->required();
  train_cmd->add_option("--set", train.sets, "override a parameter: key=value (repeatable)");
  train_cmd->add_option("--episodes", train.episodes, "number of training episodes");
  train_cmd->add_option("--max-steps", train.max_steps, "step limit per episode");
  train_cmd->add_option("--seed", train.seed, "random seed (non-negative integer)")->capture_default_str();
  train_cmd->add_option("--out", train.out, "write the CSV here instead of stdout");
  train_cmd->add_flag("--quiet", train.quiet, "no summary line on stderr");
  train_cmd->footer(TrainerParamsHelp());

  mcsweep::RolloutOptions rollout;
  CLI::App* rollout_cmd =
      app.add_subcommand("rollout", "step an environment from a state with given actions");
  rollout_cmd->add_option("--env", rollout.env, "MountainCar-v0 or MountainCarContinuous-v0")
      ->required();
  rollout_cmd->add_option("--position", rollout.position, "start position in [-1.2, 0.6]")
      ->required();
  rollout_cmd->add_option("--velocity", rollout.velocity, "start velocity in [-0.07, 0.07]")
      ->required();
  rollout_cmd->add_option("--actions", rollout.actions, "comma-separated actions, e.g. 2,2,0")
      ->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (train_cmd->parsed()) return mcsweep::RunTrain(train, std::cout, std::cerr);
  if (rollout_cmd->parsed()) return mcsweep::RunRollout(rollout, std::cout, std::cerr);
  return 2;
}
