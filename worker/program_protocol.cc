#include "worker/program_protocol.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/program_params.h"
#include "common/text.h"

namespace mcsweep {
namespace {

using Json = nlohmann::json;

constexpr int64_t kMaxEpisodeIndex = std::numeric_limits<int64_t>::max() / 2;
constexpr int64_t kMaxSteps = 1000000000;

Status Bad(const std::string& what) { return Status::InvalidArgument(what); }

// `v` as an integer in [lo, hi], or why not.
StatusOr<int64_t> IntField(const Json& v, const char* key, int64_t lo, int64_t hi) {
  if (!v.is_number_integer()) return Bad(std::string(key) + ": expected an integer");
  const int64_t i = v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi)
                        ? hi + 1
                        : v.get<int64_t>();
  if (i < lo || i > hi) {
    return Bad(std::string(key) + ": expected an integer in [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "]");
  }
  return i;
}

StatusOr<double> RealField(const Json& v, const std::string& key) {
  if (!v.is_number()) return Bad(key + ": expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) return Bad(key + ": expected a finite number");
  return d;
}

StatusOr<ProgramEpisode> Episode(const Json& j) {
  for (const auto& [key, value] : j.items()) {
    if (key != "episode" && key != "reward" && key != "steps" && key != "metrics") {
      return Bad("unknown key '" + Utf8Head(key, 64) +
                 "'; an episode has episode, reward, steps and metrics");
    }
  }
  ProgramEpisode e;
  for (const char* key : {"reward", "steps"}) {
    if (!j.contains(key)) return Bad(std::string(key) + ": missing");
  }
  auto episode = IntField(j["episode"], "episode", 0, kMaxEpisodeIndex);
  if (!episode.ok()) return episode.status();
  auto reward = RealField(j["reward"], "reward");
  if (!reward.ok()) return reward.status();
  auto steps = IntField(j["steps"], "steps", 0, kMaxSteps);
  if (!steps.ok()) return steps.status();
  e.episode = *episode;
  e.reward = *reward;
  e.steps = *steps;
  if (j.contains("metrics")) {
    const Json& m = j["metrics"];
    if (!m.is_object()) return Bad("metrics: expected an object of names and numbers");
    if (m.size() > kMaxProgramMetrics) {
      return Bad("metrics: " + std::to_string(m.size()) + " of them; at most " +
                 std::to_string(kMaxProgramMetrics));
    }
    for (const auto& [name, value] : m.items()) {
      if (!IsMetricName(name)) {
        return Bad("metrics: the name '" + Utf8Head(name, 64) + "' is not 1 to " +
                   std::to_string(kMaxProgramNameBytes) + " of letters, digits, '_', '.', '-'");
      }
      auto v = RealField(value, "metrics." + name);
      if (!v.ok()) return v.status();
      e.metrics.emplace_back(name, *v);
    }
  }
  return e;
}

// A file the program names, {"KEY": PATH, "episode": i} (a checkpoint or an artifact): its
// path and episode, or why not.
StatusOr<std::pair<std::string, int64_t>> NamedFile(const Json& j, const char* key) {
  for (const auto& [k, value] : j.items()) {
    if (k != key && k != "episode") {
      return Bad("unknown key '" + Utf8Head(k, 64) + "'; a" +
                 (std::string(key) == "artifact" ? "n " : " ") + key + " line has " + key +
                 " and episode");
    }
  }
  const Json& path = j[key];
  if (!path.is_string() || path.get<std::string>().empty() ||
      path.get<std::string>().size() > kMaxCheckpointPathBytes ||
      path.get<std::string>().find('\0') != std::string::npos) {
    return Bad(std::string(key) + ": expected a file path of 1 to " +
               std::to_string(kMaxCheckpointPathBytes) + " bytes");
  }
  if (!j.contains("episode")) return Bad("episode: missing");
  auto episode = IntField(j["episode"], "episode", 0, kMaxEpisodeIndex);
  if (!episode.ok()) return episode.status();
  return std::make_pair(path.get<std::string>(), *episode);
}

}  // namespace

StatusOr<std::pair<std::string, int64_t>> ProgramParamsAndEpisodes(const std::string& json) {
  Json params = Json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!params.is_object() || !params.contains("episodes") ||
      !params["episodes"].is_number_integer() || params["episodes"].get<int64_t>() < 1) {
    return Status::InvalidArgument("the job's parameters hold no episode count");
  }
  const int64_t episodes = params["episodes"].get<int64_t>();
  params.erase("episodes");
  return std::make_pair(params.dump(), episodes);
}

std::string ProgramJobLine(const ProgramJob& job) {
  Json j;
  j["version"] = kProgramProtocolVersion;
  j["job_id"] = job.job_id;
  j["sweep_id"] = job.sweep_id;
  j["seed"] = job.seed;
  j["episodes"] = job.episodes;
  j["params"] = Json::parse(job.params_json, nullptr, false);
  j["resume"] = job.resume ? Json(*job.resume) : Json(nullptr);
  j["checkpoint_dir"] = job.checkpoint_dir;
  j["resources"] = {{"cpus", job.cpus},
                    {"cpu_ids", job.cpu_ids},
                    {"gpus", job.gpu_ids},
                    {"memory_mib", job.memory_mib > 0 ? Json(job.memory_mib) : Json(nullptr)}};
  return j.dump();
}

std::string AskedJobLine(const AskedJob& asked) {
  Json j = Json::parse(ProgramJobLine(asked.job));
  j["checkpoint_dir"] = nullptr;
  j["attempt"] = asked.attempt;
  j["ticket"] = asked.ticket;
  j["timeout"] = asked.timeout_seconds;
  return j.dump();
}

StatusOr<AskedJob> ParseAskedJobLine(std::string_view line) {
  const Json j = Json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return Status::InvalidArgument("not a JSON object (the line ask printed)");
  const auto integer = [&j](const char* key) -> std::optional<int64_t> {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number_integer()) return std::nullopt;
    return it->get<int64_t>();
  };
  const auto job_id = integer("job_id"), attempt = integer("attempt");
  const auto ticket = j.find("ticket");
  if (!job_id || !attempt || *attempt < 1 || *attempt > INT32_MAX || ticket == j.end() ||
      !ticket->is_string() || ticket->get<std::string>().size() != 32) {
    return Status::InvalidArgument(
        "expected the line ask printed: its job_id, attempt and ticket (32 hex digits)");
  }
  AskedJob out;
  out.job.job_id = *job_id;
  out.attempt = static_cast<int>(*attempt);
  out.ticket = ticket->get<std::string>();
  return out;
}

EpisodeResult AsEpisodeResult(const ProgramEpisode& e) {
  EpisodeResult r;
  r.episode = e.episode;
  r.total_reward = e.reward;
  r.steps = e.steps;
  r.metrics = e.metrics;
  return r;
}

std::string CheckpointRequestLine() { return R"({"checkpoint": true})"; }

std::string StopAfterLine(int64_t episodes) {
  return R"({"stop_after": )" + std::to_string(episodes) + "}";
}

namespace {

// Whether `line` holds a bare NaN or Infinity (outside a string): what Python's json.dumps writes
// for a number that is not finite, and no JSON parser takes.
bool HasBareNonFinite(std::string_view line) {
  bool in_string = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if (line.substr(i, 3) == "NaN" || line.substr(i, 8) == "Infinity") return true;
  }
  return false;
}

}  // namespace

StatusOr<ProgramLine> ParseProgramLine(std::string_view line) {
  Json j = Json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() && HasBareNonFinite(line)) {
    return Bad(
        "a number that is not finite (NaN or Infinity, which JSON has not): a reward and "
        "every metric must be finite");
  }
  if (j.is_discarded()) return Bad("not a JSON object");
  if (!j.is_object()) return Bad("not a JSON object");
  if (j.contains("checkpoint")) {
    auto c = NamedFile(j, "checkpoint");
    if (!c.ok()) return c.status();
    return ProgramLine(ProgramCheckpoint{std::move(c->first), c->second, {}});
  }
  if (j.contains("artifact")) {
    auto a = NamedFile(j, "artifact");
    if (!a.ok()) return a.status();
    return ProgramLine(ProgramArtifactFile{std::move(a->first), a->second, {}});
  }
  if (!j.contains("episode")) {
    return Bad("neither an episode, a checkpoint nor an artifact (no \"episode\")");
  }
  auto e = Episode(j);
  if (!e.ok()) return e.status();
  return ProgramLine(*std::move(e));
}

}  // namespace mcsweep
