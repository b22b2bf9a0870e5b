// The long-running roles and their keys: `mcsweep keygen`, `mcsweep coordinator`,
// `mcsweep worker`.
#include <spdlog/spdlog.h>

#include <ostream>
#include <thread>

#include "client/agent_view/model_size.h"
#include "client/command_util.h"
#include "client/dashboard/dashboard.h"
#include "client/query/commands.h"
#include "client/service/commands.h"
#include "client/service/model_check.h"
#include "client/service/worker_offer.h"
#include "common/transport.h"
#include "coordinator/coordinator.h"
#include "coordinator/store.h"
#include "worker/trainer.h"
#include "worker/worker_loop.h"

namespace mcsweep {
namespace {

// The coordinator's CURVE keys and allow-list from its options (disabled without a secret).
// Reads each of `paths` (.pub files) into `allowed` with `role`; a key given for both roles is
// an error.
Status AllowKeys(const std::vector<std::string>& paths, PeerRole role, const char* option,
                 std::map<std::string, PeerRole>* allowed) {
  for (const std::string& path : paths) {
    auto key = ReadKeyFile(path);
    if (!key.ok()) return key.status().WithContext(option);
    const auto [it, fresh] = allowed->emplace(key->public_key, role);
    if (!fresh && it->second != role) {
      return Status::InvalidArgument(
          std::string(option) + " " + path + ": this key is also given as a " +
          std::string(PeerRoleName(it->second)) + "'s; a key has one role");
    }
  }
  return Status::Ok();
}

StatusOr<ServerSecurity> LoadServerSecurity(const CoordinatorCommandOptions& options) {
  ServerSecurity security;
  if (!options.curve_allow.empty()) {
    return Status::InvalidArgument(
        "--curve-allow: keys are given by role now: --curve-workers worker.pub ... for the "
        "workers, --curve-clients client.pub ... for submit, status and the other clients");
  }
  if (options.curve_secret.empty()) {
    if (!options.curve_workers.empty() || !options.curve_clients.empty()) {
      return Status::InvalidArgument(
          "--curve-workers and --curve-clients need --curve-secret (our .key)");
    }
    return security;
  }
  auto keys = ReadKeyFile(options.curve_secret);
  if (!keys.ok()) return keys.status().WithContext("--curve-secret");
  if (keys->secret_key.empty()) {
    return Status::InvalidArgument("--curve-secret " + options.curve_secret +
                                   ": no secret key (give the .key file)");
  }
  security.keys = *keys;
  MCSWEEP_RETURN_IF_ERROR(
      AllowKeys(options.curve_workers, PeerRole::kWorker, "--curve-workers", &security.allowed));
  MCSWEEP_RETURN_IF_ERROR(
      AllowKeys(options.curve_clients, PeerRole::kClient, "--curve-clients", &security.allowed));
  return security;
}

// Off loopback only with keys, or when told --insecure.
Status CheckBindEndpoints(const CoordinatorCommandOptions& options,
                          const ServerSecurity& security) {
  for (const std::string& endpoint : options.bind) {
    if (!IsLoopbackEndpoint(endpoint) && !security.enabled() && !options.insecure) {
      return Status::InvalidArgument(
          "--bind " + endpoint +
          ": refusing to listen off loopback without authentication. Give keys "
          "(--curve-secret coordinator.key --curve-workers worker.pub --curve-clients "
          "client.pub ..., made by mcsweep keygen), or pass --insecure on a network you "
          "trust.");
    }
  }
  return Status::Ok();
}

}  // namespace

int RunKeygen(const std::string& name, std::ostream& out, std::ostream& err) {
  auto keys = GenerateCurveKeyPair();
  if (!keys.ok()) return Fail(err, "keygen", keys.status());
  const Status s = WriteKeyFiles(name, *keys);
  if (!s.ok()) return Fail(err, "keygen", s);
  out << name << ".key (secret, keep it private) and " << name
      << ".pub (give it out): " << keys->public_key << "\n";
  return 0;
}

int RunCoordinatorCommand(const CoordinatorCommandOptions& given, const std::atomic<bool>& stop,
                          std::ostream& out, std::ostream& err) {
  CoordinatorCommandOptions options = given;
  if (options.bind.empty()) {  // a socket only this user can reach: safe on a shared machine
    auto local = EndpointOrPrivate("");
    if (!local.ok()) return Fail(err, "coordinator", local.status());
    options.bind = {*local};
  }
  auto security = LoadServerSecurity(options);
  if (!security.ok()) return Fail(err, "coordinator", security.status());
  const Status endpoints = CheckBindEndpoints(options, *security);
  if (!endpoints.ok()) return Fail(err, "coordinator", endpoints);
  for (const std::string& endpoint : options.bind) {
    if (endpoint.rfind("tcp://", 0) == 0 && !security->enabled() && !options.insecure) {
      spdlog::warn(
          "{}: without keys, any user of this machine may connect as a worker or a "
          "client (the default, no --bind, is a socket only you can reach; mcsweep "
          "keygen makes keys for TCP)",
          endpoint);
    }
  }
  auto store = Store::Open(options.db);
  if (!store.ok()) return Fail(err, "coordinator", store.status());
  // The dashboard reads the same file through connections of its own, read-only.
  std::unique_ptr<DashboardServer> dashboard;
  if (!options.http.empty()) {
    auto opened = OpenDashboard(options.db, options.http, options.http_token_file, out, true,
                                TrainedModelSize);
    if (!opened.ok()) return Fail(err, "coordinator", opened.status());
    dashboard = std::move(opened).value();
  }
  TransportContext ctx;
  CoordinatorOptions copts;
  copts.max_jobs = options.max_jobs;
  copts.heartbeat_interval = options.heartbeat_ms / 1000.0;
  copts.liveness = options.liveness;
  copts.max_heartbeats_per_second = options.max_heartbeats;
  copts.jobs_ahead = 1;  // a short job waits on its worker for a core
  copts.max_attempts = options.max_attempts;
  copts.stall_seconds = options.stall_seconds;
  copts.security = *security;
  copts.environments = RegisteredEnvironments();
  copts.check_job = RegisteredJobCheck();
  copts.check_model = RegisteredModelCheck();
  Coordinator coordinator(ctx, **store, RegisteredAlgorithms(), copts);
  for (const std::string& endpoint : options.bind) {
    auto bound = coordinator.Bind(endpoint);
    if (!bound.ok()) return Fail(err, "coordinator", bound.status());
    // The bound endpoint on stdout, so scripts binding port * learn the port.
    out << "listening on " << *bound << std::endl;
  }
  const Status recovered = coordinator.Recover();
  if (!recovered.ok()) return Fail(err, "coordinator", recovered);
  std::thread serving;
  if (dashboard) {
    serving = std::thread([&dashboard, &stop] {
      if (const Status s = dashboard->Serve(stop); !s.ok()) {
        spdlog::error("dashboard: {}", s.message());
      }
    });
  }
  const Status s = coordinator.Run(stop);
  if (dashboard) {
    dashboard->Stop();
    serving.join();
  }
  if (!s.ok()) return Fail(err, "coordinator", s);
  return 0;
}

int RunWorkerCommand(const WorkerCommandOptions& options, const std::atomic<bool>& stop,
                     std::ostream& err) {
  auto security = LoadClientSecurity(options.keys);
  if (!security.ok()) return Fail(err, "worker", security.status());
  TransportContext ctx;
  WorkerOptions wopts;
  auto endpoint = EndpointOrPrivate(options.connect);
  if (!endpoint.ok()) return Fail(err, "worker", endpoint.status());
  wopts.endpoint = *endpoint;
  if (options.threads > 0 && (options.cpus > 0 || !options.cpu_set.empty())) {
    return Fail(err, "worker",
                Status::InvalidArgument("give --threads (CPUs counted) or --cpus/--cpu-set "
                                        "(CPUs pinned), not both"));
  }
  auto offer = CheckOffer(options.cpus, options.cpu_set, options.gpus, options.memory_mib);
  if (!offer.ok()) return Fail(err, "worker", offer.status());
  wopts.threads = DefaultThreads(options.threads);
  wopts.cpu_ids = offer->cpu_ids;
  wopts.gpu_ids = offer->gpu_ids;
  wopts.memory_mib = offer->memory_mib;
  wopts.name = options.name;
  wopts.heartbeat_interval = options.heartbeat_ms / 1000.0;
  wopts.security = *security;
  wopts.max_job_bytes = options.max_job_mib << 20;
  wopts.checkpoint_seconds = options.checkpoint_seconds;
  wopts.exit_when_idle = options.exit_when_idle;
  wopts.work_dir = options.work_dir;
  wopts.program_max_processes = options.program_max_processes;
  wopts.program_max_bytes_per_second = options.program_max_output_mib << 20;
  auto programs = ParsePrograms(options.programs);
  if (!programs.ok()) return Fail(err, "worker", programs.status());
  wopts.programs = std::move(programs).value();
  Worker worker(ctx, wopts);
  const Status s = worker.Run(stop);
  if (!s.ok()) return Fail(err, "worker", s);
  return 0;
}

}  // namespace mcsweep
