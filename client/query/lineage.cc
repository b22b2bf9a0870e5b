#include "client/query/lineage.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "client/output_cells.h"
#include "common/params.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// The sweep-level keys of a sweep file; every other parameter goes under `parameters:`.
bool TopLevel(const std::string& key) { return key == "episodes" || key == "max_steps"; }

// Each parameter's value as a sweep file writes it: strings quoted (as JSON, which YAML reads),
// so that "yes" stays a string.
std::map<std::string, std::string> YamlValues(const std::string& params_json) {
  std::map<std::string, std::string> out;
  const nlohmann::json params = nlohmann::json::parse(params_json, nullptr, false);
  for (auto [k, v] : ParamFields(params_json)) {
    if (params.is_object() && params.contains(k) && params[k].is_string()) v = params[k].dump();
    out[k] = v;
  }
  return out;
}

}  // namespace

std::string FormatLineage(const std::vector<LineageStep>& steps, const std::string& format) {
  // One row per member and generation: its seeds share parameters, parent and score.
  const std::vector<const LineageStep*> rows = MemberSteps(steps);
  std::map<std::string, std::set<std::string>> values;
  for (const LineageStep* s : rows) {
    for (const auto& [k, v] : ParamFields(s->params_json)) values[k].insert(v);
  }
  std::vector<std::string> varying;
  for (const auto& [k, vs] : values) {
    if (vs.size() > 1) varying.push_back(k);
  }
  std::vector<std::string> header = {"generation", "episode", "member", "from", "score"};
  header.insert(header.end(), varying.begin(), varying.end());
  std::vector<std::vector<std::string>> cells;
  for (const LineageStep* s : rows) {
    std::map<std::string, std::string> fields = ParamMap(s->params_json);
    std::vector<std::string> row = {
        std::to_string(s->generation), std::to_string(s->episode), std::to_string(s->member),
        s->exploited() ? std::to_string(s->parent_member) : "", Optional(s->score)};
    for (const std::string& k : varying) row.push_back(fields[k]);
    cells.push_back(std::move(row));
  }
  return Rows(header, cells, format);
}

StatusOr<std::vector<LineSegment>> LineOf(const std::vector<LineageStep>& steps, int64_t job_id) {
  std::map<std::pair<int64_t, int64_t>, const LineageStep*> at;  // (job, generation)
  int64_t last = -1;
  for (const LineageStep& s : steps) {
    at[{s.job_id, s.generation}] = &s;
    if (s.job_id == job_id) last = std::max(last, s.generation);
  }
  if (last < 0) {
    return Status::NotFound(fmt::format(
        "job {} has no lineage: it is not a member of a population-based training sweep, or "
        "no generation of it was decided yet",
        job_id));
  }
  std::vector<LineSegment> line;
  int64_t job = job_id;
  for (int64_t g = last; g >= 0; --g) {
    const auto it = at.find({job, g});
    if (it == at.end()) {
      return Status::Internal(
          fmt::format("the lineage of job {} lacks job {} at generation {}", job_id, job, g));
    }
    line.push_back({it->second->episode, job, it->second->params_json});
    // Its state there was the parent's, trained in the generation before.
    if (g > 0) job = it->second->parent_job_id;
  }
  std::reverse(line.begin(), line.end());
  return line;
}

std::string ReplayFile(const std::string& name, const std::string& algorithm, uint64_t seed,
                       const std::vector<LineSegment>& line, const std::string& header) {
  std::vector<std::map<std::string, std::string>> values;
  for (const LineSegment& s : line) values.push_back(YamlValues(s.params_json));
  std::string out;
  for (size_t start = 0; start < header.size();) {
    const size_t end = std::min(header.find('\n', start), header.size());
    out += "# " + header.substr(start, end - start) + "\n";
    start = end + 1;
  }
  out += "name: " + nlohmann::json(name).dump() + "\nalgorithm: " + algorithm + "\n";
  const std::map<std::string, std::string>& final_values = values.back();
  for (const auto& [k, v] : final_values) {
    if (TopLevel(k)) out += k + ": " + v + "\n";
  }
  out += fmt::format("seeds: [{}]\nparameters:\n", seed);
  for (const auto& [k, v] : final_values) {
    if (TopLevel(k)) continue;
    std::vector<std::pair<int64_t, std::string>> points;
    for (size_t i = 0; i < line.size(); ++i) {
      const std::string& value = values[i].at(k);
      if (points.empty() || points.back().second != value) points.emplace_back(line[i].from, value);
    }
    if (points.size() == 1) {
      out += "  " + k + ": " + v + "\n";
      continue;
    }
    std::vector<std::string> text;
    for (const auto& [episode, value] : points)
      text.push_back(fmt::format("{}: {}", episode, value));
    out += "  " + k + ": {schedule: {" + fmt::format("{}", fmt::join(text, ", ")) + "}}\n";
  }
  return out;
}

}  // namespace mcsweep
