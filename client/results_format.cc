#include "client/results_format.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "common/text.h"

namespace mcsweep {
namespace {

// Splits flat ToJson() text into (key, raw value text) pairs, keeping their order.
std::vector<std::pair<std::string, std::string>> JsonFields(const std::string& json) {
  std::vector<std::pair<std::string, std::string>> out;
  size_t i = 1;  // past '{'
  while (i < json.size() && json[i] != '}') {
    const size_t key_end = json.find('"', i + 1);
    if (json[i] != '"' || key_end == std::string::npos) break;
    const std::string key = json.substr(i + 1, key_end - i - 1);
    size_t v = key_end + 2;  // past ":
    size_t end = v;
    int depth = 0;
    bool in_string = false;
    for (; end < json.size(); ++end) {
      const char c = json[end];
      if (in_string) {
        if (c == '\\') ++end;
        else if (c == '"') in_string = false;
      } else if (c == '"') {
        in_string = true;
      } else if (c == '[') {
        ++depth;
      } else if (c == ']') {
        --depth;
      } else if ((c == ',' || c == '}') && depth == 0) {
        break;
      }
    }
    std::string value = json.substr(v, end - v);
    if (value.size() >= 2 && value.front() == '"') value = value.substr(1, value.size() - 2);
    out.emplace_back(key, value);
    i = end + 1;
  }
  return out;
}

std::string Num(double v, int decimals) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string JsonNumber(double v) { return std::isnan(v) ? "null" : FormatDouble(v); }

std::string Table(const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows) {
  std::vector<size_t> width(header.size());
  for (size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  std::string out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t c = 0; c < cells.size(); ++c) {
      out += cells[c];
      if (c + 1 < cells.size()) out += std::string(width[c] - cells[c].size() + 2, ' ');
    }
    out += '\n';
  };
  line(header);
  for (const auto& row : rows) line(row);
  return out;
}

}  // namespace

std::vector<std::string> SweptParameters(const std::vector<JobResult>& jobs) {
  std::vector<std::string> order;
  std::map<std::string, std::set<std::string>> values;
  for (const JobResult& j : jobs) {
    for (const auto& [k, v] : JsonFields(j.params_json)) {
      if (values.count(k) == 0) order.push_back(k);
      values[k].insert(v);
    }
  }
  std::vector<std::string> swept;
  for (const std::string& k : order) {
    if (values[k].size() > 1) swept.push_back(k);
  }
  return swept;
}

std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format) {
  if (format == "json") {
    std::string out = "[";
    for (size_t i = 0; i < jobs.size(); ++i) {
      const JobResult& j = jobs[i];
      out += i ? ",\n " : "\n ";
      out += "{\"job_id\":" + std::to_string(j.job_id) + ",\"params\":" + j.params_json +
             ",\"seed\":" + std::to_string(j.seed) + ",\"status\":" + JsonQuote(j.status) +
             ",\"episodes_stored\":" + std::to_string(j.episodes) +
             ",\"final_moving_average\":" + JsonNumber(j.final_moving_average) +
             ",\"best_reward\":" + JsonNumber(j.best_reward) +
             ",\"seconds\":" + JsonNumber(j.seconds) + ",\"attempts\":" +
             std::to_string(j.attempts) + ",\"error\":" + JsonQuote(j.error) + "}";
    }
    return out + (jobs.empty() ? "]\n" : "\n]\n");
  }
  const std::vector<std::string> swept = SweptParameters(jobs);
  if (format == "csv") {
    std::vector<std::string> keys;
    if (!jobs.empty()) {
      for (const auto& [k, v] : JsonFields(jobs[0].params_json)) keys.push_back(k);
    }
    std::string out = "job_id";
    for (const std::string& k : keys) out += "," + k;
    out += ",seed,status,episodes_stored,final_moving_average,best_reward,seconds,attempts,error\n";
    for (const JobResult& j : jobs) {
      std::map<std::string, std::string> fields;
      for (const auto& [k, v] : JsonFields(j.params_json)) fields[k] = v;
      out += std::to_string(j.job_id);
      for (const std::string& k : keys) out += "," + CsvField(fields[k]);
      out += "," + std::to_string(j.seed) + "," + j.status + "," + std::to_string(j.episodes) +
             "," + (std::isnan(j.final_moving_average) ? "" : FormatDouble(j.final_moving_average)) +
             "," + (std::isnan(j.best_reward) ? "" : FormatDouble(j.best_reward)) + "," +
             FormatDouble(j.seconds) + "," + std::to_string(j.attempts) + "," +
             CsvField(j.error) + "\n";
    }
    return out;
  }
  std::vector<std::string> header = {"job"};
  for (const std::string& k : swept) header.push_back(k);
  for (const char* h : {"seed", "status", "episodes", "final_ma100", "best", "seconds"}) {
    header.push_back(h);
  }
  std::vector<std::vector<std::string>> rows;
  for (const JobResult& j : jobs) {
    std::map<std::string, std::string> fields;
    for (const auto& [k, v] : JsonFields(j.params_json)) fields[k] = v;
    std::vector<std::string> row = {std::to_string(j.job_id)};
    for (const std::string& k : swept) row.push_back(fields[k]);
    row.push_back(std::to_string(j.seed));
    row.push_back(j.status);
    row.push_back(std::to_string(j.episodes));
    row.push_back(Num(j.final_moving_average, 1));
    row.push_back(Num(j.best_reward, 1));
    row.push_back(Num(j.seconds, 2));
    rows.push_back(std::move(row));
  }
  return Table(header, rows);
}

std::string FormatStatus(const std::vector<SweepCounts>& sweeps) {
  std::vector<std::vector<std::string>> rows;
  for (const SweepCounts& s : sweeps) {
    const double pct =
        s.episodes_total > 0 ? 100.0 * static_cast<double>(s.episodes_stored) / s.episodes_total
                             : 0.0;
    rows.push_back({std::to_string(s.sweep_id), s.name, s.algorithm, std::to_string(s.queued),
                    std::to_string(s.running), std::to_string(s.done), std::to_string(s.failed),
                    std::to_string(s.cancelled),
                    std::to_string(s.episodes_stored) + "/" + std::to_string(s.episodes_total),
                    Num(pct, 1) + "%"});
  }
  return Table({"sweep", "name", "algorithm", "queued", "running", "done", "failed", "cancelled",
                "episodes", "progress"},
               rows);
}

}  // namespace mcsweep
