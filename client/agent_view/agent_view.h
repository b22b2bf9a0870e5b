// An episode of a stored agent and its maps as the page's script draws them
// (client/agent_view/agent_view.js): the data as JSON, and the self-contained page of
// `mcsweep play --format html` (the script inline; nothing fetched). Pure; safe from any thread.
#ifndef MCSWEEP_CLIENT_AGENT_VIEW_AGENT_VIEW_H_
#define MCSWEEP_CLIENT_AGENT_VIEW_AGENT_VIEW_H_

#include <string>
#include <string_view>
#include <vector>

#include "client/agent_view/agent_run.h"
#include "worker/model.h"

namespace mcsweep {

// The maps' grid: cells across (positions) and up (velocities).
inline constexpr int kMapColumns = 100;
inline constexpr int kMapRows = 100;

// The view's data: `steps` of `model` (the episode) and its maps over a kMapColumns x kMapRows
// grid, under `title`. JSON that may stand inside a <script> element ("</" is written "<\/").
std::string AgentViewData(AgentModel& model, const std::string& title,
                          const std::vector<AgentStep>& steps);

// `page` with the view's script in place of its /*AGENT_VIEW_JS*/.
std::string WithAgentViewJs(std::string_view page);
// The page of `mcsweep play --format html` showing `data` (AgentViewData).
std::string PlayPage(const std::string& data);

// The view's script and the play page's template, compiled in (agent_assets.cc, generated).
std::string_view AgentViewJs();
std::string_view PlayPageTemplate();

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENT_VIEW_AGENT_VIEW_H_
