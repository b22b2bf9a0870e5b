#include "client/episode_csv.h"

#include <cmath>

#include "common/text.h"

namespace mcsweep {
namespace {

std::string Optional(double v) { return std::isnan(v) ? std::string() : FormatDouble(v); }

}  // namespace

const char* EpisodeCsvHeader() {
  return "episode,total_reward,steps,reached_goal,epsilon,seconds,eval_reward\n";
}

std::string EpisodeCsvRow(const EpisodeResult& r) {
  std::string row = std::to_string(r.episode);
  row += ',';
  row += FormatDouble(r.total_reward);
  row += ',';
  row += std::to_string(r.steps);
  row += r.reached_goal ? ",1," : ",0,";
  row += Optional(r.epsilon);
  row += ',';
  row += FormatDouble(r.seconds);
  row += ',';
  row += Optional(r.eval_reward);
  row += '\n';
  return row;
}

}  // namespace mcsweep
