#include "client/results_format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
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
        if (c == '\\')
          ++end;
        else if (c == '"')
          in_string = false;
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
             ",\"seconds\":" + JsonNumber(j.seconds) +
             ",\"attempts\":" + std::to_string(j.attempts) + ",\"error\":" + JsonQuote(j.error) +
             "}";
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
             "," +
             (std::isnan(j.final_moving_average) ? "" : FormatDouble(j.final_moving_average)) +
             "," + (std::isnan(j.best_reward) ? "" : FormatDouble(j.best_reward)) + "," +
             FormatDouble(j.seconds) + "," + std::to_string(j.attempts) + "," + CsvField(j.error) +
             "\n";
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

std::string ParamText(const std::string& params_json, const std::string& key) {
  for (const auto& [k, v] : JsonFields(params_json)) {
    if (k == key) return v;
  }
  return "";
}

Status SortResults(const std::string& spec, std::vector<JobResult>* jobs) {
  std::string key = spec;
  int direction = 0;  // 0: the key's natural order
  if (const size_t colon = spec.rfind(':'); colon != std::string::npos) {
    const std::string dir = spec.substr(colon + 1);
    if (dir != "asc" && dir != "desc") {
      return Status::InvalidArgument("--sort " + spec + ": expected KEY, KEY:asc or KEY:desc");
    }
    key = spec.substr(0, colon);
    direction = dir == "asc" ? 1 : -1;
  }
  // Each job's sort value: a number where there is one, else text.
  std::function<double(const JobResult&)> number;
  std::function<std::string(const JobResult&)> text;
  bool score = false;
  if (key == "final_moving_average" || key == "final") {
    number = [](const JobResult& j) { return j.final_moving_average; };
    score = true;
  } else if (key == "best") {
    number = [](const JobResult& j) { return j.best_reward; };
    score = true;
  } else if (key == "job") {
    number = [](const JobResult& j) { return static_cast<double>(j.job_id); };
  } else if (key == "seed") {
    number = [](const JobResult& j) { return static_cast<double>(j.seed); };
  } else if (key == "episodes") {
    number = [](const JobResult& j) { return static_cast<double>(j.episodes); };
  } else if (key == "seconds") {
    number = [](const JobResult& j) { return j.seconds; };
  } else if (key == "status") {
    text = [](const JobResult& j) { return j.status; };
  } else {
    const bool known = std::any_of(jobs->begin(), jobs->end(), [&](const JobResult& j) {
      return !ParamText(j.params_json, key).empty();
    });
    if (!known && !jobs->empty()) {
      return Status::InvalidArgument("--sort " + spec +
                                     ": not a column (job, seed, status, episodes, "
                                     "final_moving_average, best, seconds) nor a parameter");
    }
    const bool numeric = std::all_of(jobs->begin(), jobs->end(), [&](const JobResult& j) {
      return ParseDouble(ParamText(j.params_json, key)).has_value();
    });
    if (numeric) {
      number = [key](const JobResult& j) { return *ParseDouble(ParamText(j.params_json, key)); };
    } else {
      text = [key](const JobResult& j) { return ParamText(j.params_json, key); };
    }
  }
  const bool descending = direction == 0 ? score : direction < 0;
  std::stable_sort(jobs->begin(), jobs->end(), [&](const JobResult& a, const JobResult& b) {
    if (number) {
      const double x = number(a), y = number(b);
      if (std::isnan(x) || std::isnan(y)) return !std::isnan(x) && std::isnan(y);
      return descending ? x > y : x < y;
    }
    return descending ? text(a) > text(b) : text(a) < text(b);
  });
  return Status::Ok();
}

EpisodeExporter::EpisodeExporter(std::ostream& out, std::string format,
                                 const std::vector<JobResult>& jobs)
    : out_(out), format_(std::move(format)) {
  if (!jobs.empty()) {
    for (const auto& [k, v] : JsonFields(jobs[0].params_json)) keys_.push_back(k);
  }
  for (const JobResult& j : jobs) jobs_[j.job_id] = j;
  // A parameter named like an episode column (epsilon: the initial rate, beside the episode's
  // own) is exported as param_<name>, so no column name appears twice.
  static const std::set<std::string> kEpisodeColumns = {"job_id",       "seed",    "episode",
                                                        "total_reward", "steps",   "reached_goal",
                                                        "epsilon",      "seconds", "eval_reward"};
  for (const std::string& k : keys_) {
    names_[k] = kEpisodeColumns.count(k) != 0 ? "param_" + k : k;
  }
  if (format_ == "csv") {
    out_ << "job_id";
    for (const std::string& k : keys_) out_ << "," << names_[k];
    out_ << ",seed,episode,total_reward,steps,reached_goal,epsilon,seconds,eval_reward\n";
  } else {
    out_ << "[";
  }
}

void EpisodeExporter::Row(int64_t job_id, const EpisodeResult& r) {
  const auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return;
  const JobResult& job = it->second;
  auto optional = [](double v) { return std::isnan(v) ? std::string() : FormatDouble(v); };
  if (format_ == "csv") {
    std::map<std::string, std::string> fields;
    for (const auto& [k, v] : JsonFields(job.params_json)) fields[k] = v;
    out_ << job_id;
    for (const std::string& k : keys_) out_ << "," << CsvField(fields[k]);
    out_ << "," << job.seed << "," << r.episode << "," << FormatDouble(r.total_reward) << ","
         << r.steps << "," << (r.reached_goal ? 1 : 0) << "," << optional(r.epsilon) << ","
         << FormatDouble(r.seconds) << "," << optional(r.eval_reward) << "\n";
    return;
  }
  std::string params;
  for (const auto& [k, v] : JsonFields(job.params_json)) {
    const auto name = names_.find(k);
    const bool is_text = !ParseDouble(v) && v != "true" && v != "false" && v.front() != '[';
    params += "," + JsonQuote(name == names_.end() ? k : name->second) + ":" +
              (is_text ? JsonQuote(v) : v);
  }
  out_ << (first_ ? "\n" : ",\n") << "{\"job_id\":" << job_id << params << ",\"seed\":" << job.seed
       << ",\"episode\":" << r.episode << ",\"total_reward\":" << FormatDouble(r.total_reward)
       << ",\"steps\":" << r.steps << ",\"reached_goal\":" << (r.reached_goal ? "true" : "false")
       << ",\"epsilon\":" << JsonNumber(r.epsilon) << ",\"seconds\":" << FormatDouble(r.seconds)
       << ",\"eval_reward\":" << JsonNumber(r.eval_reward) << "}";
  first_ = false;
}

void EpisodeExporter::Finish() {
  if (format_ != "csv") out_ << (first_ ? "]\n" : "\n]\n");
}

std::string FormatStatus(const std::vector<SweepCounts>& sweeps) {
  std::vector<std::vector<std::string>> rows;
  for (const SweepCounts& s : sweeps) {
    const double pct = s.episodes_total > 0
                           ? 100.0 * static_cast<double>(s.episodes_stored) / s.episodes_total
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
