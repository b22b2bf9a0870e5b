#include "client/agent_view/agent_view.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace mcsweep {
namespace {

// `text` with `placeholder` replaced by `with` (once).
std::string Replace(std::string text, std::string_view placeholder, std::string_view with) {
  const size_t at = text.find(placeholder);
  if (at != std::string::npos) text.replace(at, placeholder.size(), with);
  return text;
}

}  // namespace

std::string AgentViewData(AgentModel& model, const std::string& title,
                          const std::vector<AgentStep>& steps) {
  const AgentMap map = MapAgent(model, kMapColumns, kMapRows);
  const bool discrete = model.environment() == MountainCar::kName;
  nlohmann::ordered_json d;
  d["title"] = title;
  d["environment"] = std::string(model.environment());
  d["discrete"] = discrete;
  d["goal"] = discrete ? MountainCar::kGoalPosition : MountainCarContinuous::kGoalPosition;
  auto& positions = d["positions"] = nlohmann::ordered_json::array();
  auto& velocities = d["velocities"] = nlohmann::ordered_json::array();
  auto& actions = d["actions"] = nlohmann::ordered_json::array();
  auto& rewards = d["rewards"] = nlohmann::ordered_json::array();
  for (const AgentStep& s : steps) {
    positions.push_back(s.state.position);
    velocities.push_back(s.state.velocity);
    if (std::isnan(s.action)) {
      actions.push_back(nullptr);
    } else if (discrete) {
      actions.push_back(static_cast<int>(s.action));
    } else {
      actions.push_back(s.action);
    }
    rewards.push_back(s.reward);
  }
  std::vector<double> map_positions, map_velocities;
  for (int c = 0; c < map.columns; ++c) map_positions.push_back(map.position(c));
  for (int r = 0; r < map.rows; ++r) map_velocities.push_back(map.velocity(r));
  // A cell training never updated: its value and action are the table's start, not learnt.
  std::vector<int> learnt;
  for (const bool l : map.learnt) learnt.push_back(l ? 1 : 0);
  d["map"] = {{"columns", map.columns},
              {"rows", map.rows},
              {"positions", map_positions},
              {"velocities", map_velocities},
              {"actions", map.actions},
              {"values", map.values},
              {"learnt", learnt}};
  d["value_label"] =
      model.algorithm() == "a2c" ? "the critic's V(s)" : "max over actions of Q(s, a)";
  std::string out = d.dump();
  for (size_t at = 0; (at = out.find("</", at)) != std::string::npos; at += 3) {
    out.replace(at, 2, "<\\/");
  }
  return out;
}

std::string WithAgentViewJs(std::string_view page) {
  return Replace(std::string(page), "/*AGENT_VIEW_JS*/", AgentViewJs());
}

std::string PlayPage(const std::string& data) {
  return Replace(WithAgentViewJs(PlayPageTemplate()), "/*AGENT_DATA*/", data);
}

}  // namespace mcsweep
