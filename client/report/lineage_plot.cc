#include "client/report/lineage_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "client/report/svg_plot.h"

namespace mcsweep {
namespace {

// A member at one generation: its score, and the member whose state it took (-1: kept its own).
struct MemberStep {
  int64_t episode = 0;
  double score = NAN;
  int64_t took = -1;
};

}  // namespace

std::string LineageSection(const std::vector<LineageStep>& lineage,
                           const std::vector<JobResult>& jobs, const Objective& objective) {
  if (lineage.empty()) return "";
  int64_t episodes = 0;  // where the final scores go: the jobs' end
  for (const JobResult& j : jobs) episodes = std::max(episodes, j.episodes);
  // By member, then generation: its seeds share score and parent.
  std::map<int64_t, std::map<int64_t, MemberStep>> members;
  std::map<int64_t, int> exploits;  // by generation: members that took another's state
  for (const LineageStep* s : MemberSteps(lineage)) {
    if (s->generation == 0) continue;
    members[s->member][s->generation] = {s->episode, s->score,
                                         s->exploited() ? s->parent_member : -1};
    if (s->exploited()) ++exploits[s->generation];
  }
  const std::map<int64_t, double> finals = MemberFinals(lineage, jobs, objective);
  Plot plot("Population-based training: each member's score at every generation", "episode",
            "score");
  plot.SetNote(
      "A vertical jump: the member took that member's state (and its perturbed "
      "parameters) there. The last point: its final score.");
  const bool legend = members.size() <= 10;
  for (const auto& [member, steps] : members) {
    std::vector<double> x, y;
    for (const auto& [g, m] : steps) {
      x.push_back(static_cast<double>(m.episode));
      y.push_back(m.score);
      if (m.took < 0) continue;
      const auto donor = members.find(m.took);
      const auto there = donor == members.end() ? donor->second.end() : donor->second.find(g);
      if (donor == members.end() || there == donor->second.end()) continue;
      x.push_back(static_cast<double>(m.episode));  // the jump
      y.push_back(there->second.score);
    }
    if (const auto f = finals.find(member); f != finals.end()) {
      x.push_back(static_cast<double>(episodes));
      y.push_back(f->second);
    }
    plot.AddLine(x, y, PaletteColor(static_cast<size_t>(member)), 1.5, 0.85,
                 legend ? fmt::format("member {}", member) : "", fmt::format("member {}", member));
  }
  std::string html = "<h2>Population-based training</h2>\n" + plot.Svg() + "<p class=\"note\">";
  std::string counts;
  for (const auto& [g, n] : exploits) {
    counts += fmt::format("{}generation {}: {}", counts.empty() ? "" : ", ", g, n);
  }
  html += fmt::format("{} members; members that took a better one's state: {}. ", members.size(),
                      counts.empty() ? std::string("none") : counts);
  return html +
         "<code>mcsweep results --lineage</code> lists every step; <code>mcsweep replay "
         "JOB</code> writes a member's schedule as a file that trains it again.</p>\n";
}

}  // namespace mcsweep
