#include "worker/worker_loop.h"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "common/job_status.h"
#include "common/program_params.h"
#include "common/text.h"
#include "common/wire_records.h"

namespace mcsweep {
namespace {

// The physical memory free now, for a job's estimate to fit in.
int64_t AvailableBytes() {
  const long pages = sysconf(_SC_AVPHYS_PAGES), size = sysconf(_SC_PAGESIZE);
  return pages > 0 && size > 0 ? static_cast<int64_t>(pages) * size : INT64_MAX;
}

// What a worker offers, for its first log line: "2 trainer threads on cores 0,1 (pinned), GPUs
// 0,1,2, 4096 MiB".
std::string OfferText(const WorkerOptions& o) {
  std::string offer = Plural(o.threads, "trainer thread");
  if (!o.cpu_ids.empty()) offer += " on cores " + IdList(o.cpu_ids) + " (pinned)";
  if (!o.gpu_ids.empty()) offer += ", GPUs " + IdList(o.gpu_ids);
  if (o.memory_mib > 0) offer += ", " + std::to_string(o.memory_mib) + " MiB";
  return offer;
}

std::string DefaultName() {
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  return std::string(host) + ":" + std::to_string(getpid());
}

}  // namespace

StatusOr<Worker::ReadyTrainer> Worker::MakeTrainer(const Job& job) const {
  auto info = FindTrainer(job.assignment.algorithm());
  if (!info.ok()) return info.status();
  auto schedule = ParamSchedule::FromAssignment(**info, job.assignment);
  if (!schedule.ok()) return schedule.status();
  if ((*info)->cost) {  // what it costs cannot change during a run
    const int64_t limit = options_.max_job_bytes > 0 ? options_.max_job_bytes : AvailableBytes();
    const JobCost cost = (*info)->cost(schedule->At(0));
    MCSWEEP_RETURN_IF_ERROR(CheckJobCost(cost, limit,
                                         options_.max_job_bytes > 0
                                             ? "this worker's --max-job-memory"
                                             : "the memory free on this worker"));
    // A trainer runs in this process: its memory bound is its own estimate's.
    if (const int64_t mib = job.assignment.resources().memory_mib(); mib > 0) {
      MCSWEEP_RETURN_IF_ERROR(CheckJobCost(cost, mib << 20, "its resources.memory_mib"));
    }
  }
  return ReadyTrainer{*info, std::move(schedule).value()};
}

Worker::Worker(TransportContext& ctx, WorkerOptions options)
    : ctx_(ctx), options_(std::move(options)) {
  if (options_.name.empty()) options_.name = DefaultName();
  if (!options_.clock) options_.clock = SteadySeconds;
  if (!options_.cpu_ids.empty()) options_.threads = static_cast<int>(options_.cpu_ids.size());
  if (options_.threads < 1) options_.threads = 1;
  cpu_busy_.assign(static_cast<size_t>(options_.threads), false);
  gpu_busy_.assign(options_.gpu_ids.size(), false);
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);  // -1 on failure: the poll timeout serves
}

Worker::~Worker() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    shutting_down_ = true;
    for (auto& [id, job] : jobs_) job->stop = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
  if (wake_fd_ >= 0) close(wake_fd_);
  if (own_work_root_) {
    std::error_code ec;
    std::filesystem::remove_all(work_root_, ec);
  }
}

Resources Worker::Asks(const Job& job) const {
  const wire::JobResources& r = job.assignment.resources();
  return {std::max(1, r.cpus()), std::max(0, r.gpus()), std::max<int64_t>(0, r.memory_mib())};
}

bool Worker::EverFits(const Resources& asks) const {
  return FitsIn(asks, {options_.threads, static_cast<int64_t>(options_.gpu_ids.size()),
                       options_.memory_mib > 0 ? options_.memory_mib : -1});
}

std::shared_ptr<Worker::Job> Worker::TakeRunnable() {
  const auto free_count = [](const std::vector<bool>& busy) {
    return static_cast<int64_t>(std::count(busy.begin(), busy.end(), false));
  };
  const Resources free{free_count(cpu_busy_), free_count(gpu_busy_),
                       options_.memory_mib > 0 ? options_.memory_mib - memory_held_ : -1};
  for (auto it = pending_.begin(); it != pending_.end(); ++it) {
    std::shared_ptr<Job> job = *it;
    const Resources asks = Asks(*job);
    if (!EverFits(asks)) {  // RunJob fails it, saying what this worker offers
      pending_.erase(it);
      return job;
    }
    if (!FitsIn(asks, free)) continue;
    // The lowest free cores and devices.
    for (size_t c = 0;
         c < cpu_busy_.size() && job->cpus_held.size() < static_cast<size_t>(asks.cpus); ++c) {
      if (!cpu_busy_[c]) {
        cpu_busy_[c] = true;
        job->cpus_held.push_back(static_cast<int>(c));
      }
    }
    for (size_t g = 0;
         g < gpu_busy_.size() && job->gpus_held.size() < static_cast<size_t>(asks.gpus); ++g) {
      if (!gpu_busy_[g]) {
        gpu_busy_[g] = true;
        job->gpus_held.push_back(options_.gpu_ids[g]);
      }
    }
    memory_held_ += asks.memory_mib;
    job->ran_on.set_cpus(static_cast<int32_t>(job->cpus_held.size()));
    job->ran_on.set_gpus(static_cast<int32_t>(job->gpus_held.size()));
    // The cores by their ids where this worker pins; none named where it only counts them.
    if (!options_.cpu_ids.empty()) {
      for (const int c : job->cpus_held) {
        job->ran_on.add_cpu_ids(options_.cpu_ids[static_cast<size_t>(c)]);
      }
    }
    for (const int g : job->gpus_held) job->ran_on.add_gpu_ids(g);
    pending_.erase(it);
    return job;
  }
  return nullptr;
}

void Worker::Release(Job& job) {
  for (const int c : job.cpus_held) cpu_busy_[static_cast<size_t>(c)] = false;
  for (const int id : job.gpus_held) {
    const auto at = std::find(options_.gpu_ids.begin(), options_.gpu_ids.end(), id);
    gpu_busy_[static_cast<size_t>(at - options_.gpu_ids.begin())] = false;
  }
  if (!job.cpus_held.empty()) memory_held_ -= Asks(job).memory_mib;
  job.cpus_held.clear();
  job.gpus_held.clear();
}

void Worker::TrainerThread() {
  while (true) {
    std::shared_ptr<Job> job;
    {
      // A job runs once what it asks is free here (the coordinator counts the same, but its
      // view can be a heartbeat old).
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return shutting_down_ || (job = TakeRunnable()) != nullptr; });
      if (shutting_down_) return;
    }
    RunJob(*job);
    {
      std::lock_guard<std::mutex> lock(mu_);
      Release(*job);
    }
    cv_.notify_all();
  }
}

void Worker::RunJob(Job& job) {
  int64_t episodes = 0;
  std::string error;
  // A trainer of our own failing is this worker's fault; a program's, as it says.
  wire::JobFinished::Fault fault = wire::JobFinished::FAULT_WORKER;
  // Whatever a job does wrong, it fails that job: the worker and its other jobs go on.
  const Resources asks = Asks(job);
  // Its trainer thread on the job's own cores (where this worker pins), back on all of the
  // worker's after.
  cpu_set_t before;
  const bool pinned = !options_.cpu_ids.empty() && !job.cpus_held.empty() &&
                      job.assignment.algorithm() != kProgramAlgorithm &&
                      pthread_getaffinity_np(pthread_self(), sizeof(before), &before) == 0;
  if (pinned) {
    cpu_set_t cores;
    CPU_ZERO(&cores);
    for (const int c : job.cpus_held) CPU_SET(options_.cpu_ids[static_cast<size_t>(c)], &cores);
    (void)pthread_setaffinity_np(pthread_self(), sizeof(cores), &cores);
  }
  try {
    if (!EverFits(asks)) {
      error = "it asks " + ResourcesText(asks) + "; this worker offers " +
              ResourcesText({options_.threads, static_cast<int64_t>(options_.gpu_ids.size()),
                             options_.memory_mib > 0 ? options_.memory_mib : -1});
    } else if (job.assignment.algorithm() == kProgramAlgorithm) {
      if (job.assignment.changes_size() > 0) {
        error = "a program's parameters cannot change during a run";
      } else {
        episodes = RunProgramJob(job, &error, &fault);
      }
    } else if (auto ready = MakeTrainer(job); !ready.ok()) {
      error = ready.status().message();
    } else {
      episodes = Train(job, *ready);
    }
  } catch (const std::bad_alloc&) {
    error = "out of memory (std::bad_alloc)";
  } catch (const std::exception& e) {
    error = std::string("the trainer failed: ") + e.what();
  } catch (...) {
    error = "the trainer failed with an unknown exception";
  }
  if (pinned) (void)pthread_setaffinity_np(pthread_self(), sizeof(before), &before);
  {
    std::lock_guard<std::mutex> lock(mu_);
    job.finished = true;
    job.ok = error.empty();
    job.error = error;
    job.fault = fault;
    job.episodes = episodes;
  }
  if (wake_fd_ >= 0) {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = write(wake_fd_, &one, sizeof(one));
  }
}

std::unique_ptr<Trainer> Worker::Resume(const Job& job, const ReadyTrainer& ready,
                                        int64_t* done) const {
  const uint64_t seed = job.assignment.seed();
  *done = 0;
  if (!job.assignment.checkpoint().empty()) {
    // Built with the parameters of the episode it resumes at: the trainer applies what changed
    // since the checkpoint's (Trainer::Mutate's contract).
    const int64_t at = job.assignment.checkpoint_episodes();
    std::unique_ptr<Trainer> trainer = ready.info->create(ready.schedule.At(at), seed);
    const Status restored = trainer->RestoreCheckpoint(job.assignment.checkpoint());
    if (restored.ok()) {
      *done = at;
      spdlog::info("job {}: resumed from its checkpoint after episode {}", job.id(), at);
      return trainer;
    }
    spdlog::warn("job {}: its checkpoint is unusable ({}); starting again from episode 0", job.id(),
                 restored.message());
  }
  return ready.info->create(ready.schedule.At(0), seed);
}

int64_t Worker::Train(Job& job, const ReadyTrainer& ready) {
  const ParamSchedule& schedule = ready.schedule;
  const int64_t total = schedule.episodes();
  int64_t done = 0;
  const std::unique_ptr<Trainer> trainer = Resume(job, ready, &done);
  // A scheduler's rung: run to it, keep the state there and pause.
  const int64_t pause = job.assignment.pause_after();
  const int64_t limit = pause > 0 && pause < total ? std::max(pause, done) : total;
  double last_checkpoint = options_.clock();
  bool warned = false;
  // A state goes out when it fits one frame (and comes back in an assignment); the job would
  // otherwise start again from 0.
  auto keep = [&](int64_t episodes) {
    std::string state = trainer->SaveCheckpoint();
    if (state.size() > kMaxCheckpointBytes) {
      checkpoints_too_big_.fetch_add(1);
      if (!warned) {
        spdlog::warn(
            "job {}: its checkpoint ({} bytes) is too big to send; it would restart "
            "from episode 0",
            job.id(), state.size());
      }
      warned = true;
      return;
    }
    checkpoints_taken_.fetch_add(1);
    std::lock_guard<std::mutex> lock(mu_);
    job.checkpoint = std::move(state);
    job.checkpoint_episodes = episodes;
  };
  const EpisodeCallback on_episode = [&](const EpisodeResult& r) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      job.outbox.push_back(r);
    }
    if (options_.checkpoint_seconds > 0 && r.episode + 1 < limit) {
      const double now = options_.clock();
      if (now - last_checkpoint >= options_.checkpoint_seconds) {
        last_checkpoint = now;
        keep(r.episode + 1);
      }
    }
    return true;
  };
  // Between two changes of its schedule a run goes on uninterrupted.
  int64_t at = done;
  while (at < limit && !job.stop.load()) {
    const int64_t change = schedule.NextChangeAfter(at);
    const int64_t until = change > 0 && change < limit ? change : limit;
    at += RunTrainer(*trainer, until - at, on_episode, &job.stop);
    if (at != until || until != change) break;
    if (const Status s = trainer->Mutate(schedule.At(change)); !s.ok()) {
      throw std::runtime_error(
          fmt::format("the parameter change at episode {}: {}", change, s.message()));
    }
  }
  const int64_t ran = at - done;
  // Cancelled part-way, or stopped by our own leaving: the state where it stopped goes out
  // after its episodes, so that the job resumes here (the sweep submitted again, or on another
  // worker) rather than from its last periodic checkpoint or from 0.
  if (job.stop.load() && ran > 0 && done + ran < total) {
    bool resumable = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      resumable = job.cancelled || shutting_down_;
    }
    if (resumable) keep(done + ran);
  }
  if (limit < total && done + ran == limit && !job.stop.load()) {
    keep(limit);
    std::lock_guard<std::mutex> lock(mu_);
    job.paused = true;
  }
  if (done + ran == limit && !job.stop.load() && !job.assignment.skip_model()) {
    KeepModel(job, *trainer);
  }
  return done + ran;
}

void Worker::KeepModel(Job& job, const Trainer& trainer) {
  std::string model = trainer.SaveModel();
  if (model.size() > kMaxModelBytes) {
    models_too_big_.fetch_add(1);
    spdlog::warn("job {}: its trained model ({} bytes) is too big to send; none is kept", job.id(),
                 model.size());
    return;
  }
  std::lock_guard<std::mutex> lock(mu_);
  job.model = std::move(model);
}

void Worker::Handle(const wire::Envelope& e) {
  // The coordinator sends heartbeats, jobs and acks only to workers it has registered.
  if (coordinator_seen_ == 0) {
    spdlog::info("registered with the coordinator at {}", options_.endpoint);
  } else if (silent_) {
    spdlog::info("the coordinator at {} answers again", options_.endpoint);
  }
  coordinator_seen_ = options_.clock();
  silent_ = false;
  if (e.has_heartbeat()) {
    // Bounded: at most 10 minutes between heartbeats, whatever a coordinator says.
    asked_period_ = std::clamp(e.heartbeat().interval_ms(), 0, 600000) / 1000.0;
  } else if (e.has_assignment()) {
    const wire::JobAssignment& a = e.assignment();
    spdlog::info("job {}: started (attempt {})", a.job_id(), a.attempt());
    auto job = std::make_shared<Job>();
    job->assignment = a;
    job->last_flush = options_.clock();
    {
      std::lock_guard<std::mutex> lock(mu_);
      const auto it = jobs_.find(job->id());
      if (it != jobs_.end()) {
        if (it->second->attempt() >= job->attempt()) return;  // a duplicate assignment
        // The coordinator gave up on the attempt we are running (it restarted, or thought us
        // gone) and assigned the job again: drop the old run, whose results it would refuse.
        it->second->stop = true;
      }
      jobs_[job->id()] = job;
      pending_.push_back(job);
    }
    cv_.notify_one();
  } else if (e.has_ack()) {
    unacked_.erase(e.ack().batch_seq());
    finishing_.erase(e.ack().batch_seq());
  } else if (e.has_stop_job()) {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = jobs_.find(e.stop_job().job_id());
    if (it != jobs_.end()) {
      it->second->cancelled = true;
      it->second->stop = true;
    }
  }
}

void Worker::Outgoing::Add(wire::Envelope& e, uint64_t seq) {
  frames.push_back(EncodeEnvelope(e));
  seqs.push_back(seq);
}

void Worker::QueueBatches(Job& job, double now, Outgoing* out) {
  for (size_t start = 0; start < job.outbox.size();
       start += static_cast<size_t>(options_.batch_episodes)) {
    wire::Envelope e;
    wire::EpisodeBatch* b = e.mutable_batch();
    b->set_job_id(job.id());
    b->set_attempt(job.attempt());
    const uint64_t seq = next_seq_++;
    b->set_batch_seq(seq);
    const size_t end =
        std::min(job.outbox.size(), start + static_cast<size_t>(options_.batch_episodes));
    for (size_t i = start; i < end; ++i) ToWire(job.outbox[i], b->add_episodes());
    out->Add(e, seq);
  }
  job.outbox.clear();
  job.last_flush = now;
}

void Worker::QueueCheckpoint(Job& job, Outgoing* out) {
  wire::Envelope e;
  wire::JobCheckpoint* c = e.mutable_checkpoint();
  const uint64_t seq = next_seq_++;
  c->set_job_id(job.id());
  c->set_attempt(job.attempt());
  c->set_episodes(job.checkpoint_episodes);
  c->set_data(std::move(job.checkpoint));
  c->set_seq(seq);
  job.checkpoint.clear();
  out->Add(e, seq);
}

void Worker::QueueFinished(Job& job, Outgoing* out) {
  wire::Envelope e;
  wire::JobFinished* f = e.mutable_finished();
  const uint64_t seq = next_seq_++;
  f->set_seq(seq);
  f->set_job_id(job.id());
  f->set_attempt(job.attempt());
  f->set_ok(job.ok);
  // Whatever a program wrote, cut where it may be: a protobuf string is UTF-8 or unreadable.
  f->set_error(Utf8Head(job.error, kMaxErrorBytes));
  if (!job.ok) f->set_fault(job.fault);
  f->set_episodes(job.episodes);
  f->set_stopped(job.cancelled);
  f->set_paused(job.paused && !job.cancelled);
  if (job.ok && !job.cancelled) f->set_model(std::move(job.model));
  *f->mutable_resources() = job.ran_on;
  out->Add(e, seq);  // kept until acknowledged, as the batches before it
  finishing_[seq] = {job.id(), job.attempt()};
  if (!job.ok) {
    if (options_.log_failures) {
      spdlog::warn("job {}: failed after {} episodes: {}", job.id(), job.episodes, job.error);
    }
  } else {
    spdlog::info("job {}: {} after {} episodes", job.id(),
                 job.cancelled ? JobStatusName(JobStatus::kCancelled)
                 : job.paused  ? "paused by its scheduler"
                               : JobStatusName(JobStatus::kDone),
                 job.episodes);
  }
}

void Worker::Flush(DealerSocket& socket, double now, bool final_round) {
  Outgoing out;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      Job& job = *it->second;
      const bool due = job.finished || final_round ||
                       static_cast<int>(job.outbox.size()) >= options_.batch_episodes ||
                       now - job.last_flush >= options_.batch_seconds;
      if (due && !job.outbox.empty()) QueueBatches(job, now, &out);
      // Only after the batches holding its episodes: the coordinator keeps a checkpoint once
      // every episode before it is stored.
      if (!job.checkpoint.empty() && job.outbox.empty()) QueueCheckpoint(job, &out);
      if (job.finished && job.stop.load() && !job.cancelled) {
        // Cut short by our own shutdown: not finished as far as the sweep is concerned. The
        // coordinator gives the job to another worker once this one stops answering.
        it = jobs_.erase(it);
      } else if (job.finished) {
        QueueFinished(job, &out);
        it = jobs_.erase(it);
        jobs_finished_.fetch_add(1);
      } else {
        ++it;
      }
    }
  }
  for (size_t i = 0; i < out.frames.size(); ++i) {
    socket.Send(out.frames[i]);
    unacked_[out.seqs[i]] = Unacked{out.frames[i], now};
  }
  for (auto& [seq, u] : unacked_) {
    if (now - u.sent_at >= options_.resend_after) {
      socket.Send(u.frame);
      u.sent_at = now;
    }
  }
}

wire::Envelope Worker::HeartbeatMessage() {
  wire::Envelope hb;
  wire::Heartbeat* h = hb.mutable_heartbeat();
  h->set_slots(options_.threads);
  h->set_worker(options_.name);
  h->mutable_offer()->set_cpus(options_.threads);
  h->mutable_offer()->set_gpus(static_cast<int32_t>(options_.gpu_ids.size()));
  h->mutable_offer()->set_memory_mib(options_.memory_mib);
  for (const auto& [name, command] : options_.programs) h->add_programs(name);
  {
    std::lock_guard<std::mutex> lock(mu_);
    h->set_busy(static_cast<int>(jobs_.size()));
    for (const auto& [id, job] : jobs_) {
      wire::RunningJob* r = h->add_running();
      r->set_job_id(id);
      r->set_attempt(job->attempt());
      // The cores and devices it runs on (none yet: waiting for them here).
      *r->mutable_resources() = job->ran_on;
    }
  }
  for (const auto& [seq, job] : finishing_) {
    wire::RunningJob* r = h->add_running();
    r->set_job_id(job.first);
    r->set_attempt(job.second);
  }
  return hb;
}

void Worker::NoteContact(double now) {
  if (coordinator_seen_ > 0 && !silent_ && !idle_said_ && now - last_busy_ >= 1) {
    spdlog::info("waiting for jobs");
    idle_said_ = true;  // until the worker is busy again
  }
  if (coordinator_seen_ == 0) {
    if (now - started_at_ < 5 || now < next_silence_note_) return;
    spdlog::warn(
        "no answer yet from the coordinator at {} after {:.0f} s; still trying (is it running, "
        "and listening there? With CURVE: is our .pub among its --curve-workers?)",
        options_.endpoint, now - started_at_);
    next_silence_note_ = now + 30;
  } else if (now - coordinator_seen_ > std::max(10.0, 5 * HeartbeatPeriod())) {
    // A coordinator heartbeats every second by default (its own --heartbeat-ms, or the longer
    // period it asks of a large fleet): ten seconds of silence is not a slow round.
    if (!silent_) {
      spdlog::warn(
          "no heartbeat from the coordinator at {} for {:.0f} s; still trying (running jobs go "
          "on, and their episodes are kept until it acknowledges them)",
          options_.endpoint, now - coordinator_seen_);
    }
    silent_ = true;
  }
}

void Worker::BeatIfDue(DealerSocket& socket, double now, double* last_heartbeat) {
  if (socket.TakeConnections() > 0) {
    // A new connection (a restarted coordinator's, perhaps): beat now, at our own period until
    // it asks another, so that it learns what we run before its lease ends.
    asked_period_ = 0;
    *last_heartbeat = 0;
  }
  if (now - *last_heartbeat < HeartbeatPeriod()) return;
  *last_heartbeat = now;
  wire::Envelope hb = HeartbeatMessage();
  socket.Send(EncodeEnvelope(hb));
}

Status Worker::Run(const std::atomic<bool>& stop) {
  // The routing id is new at every start (a real clock's reading), so a restarted worker is a
  // new peer.
  DealerSocket socket(ctx_, options_.name + "#" + std::to_string(SteadySeconds()),
                      options_.security);
  socket.WatchConnections(ctx_);
  MCSWEEP_RETURN_IF_ERROR(socket.Connect(options_.endpoint));
  started_at_ = options_.clock();
  last_busy_ = started_at_;
  spdlog::info("worker {}: {}, connecting to {}{}; waiting for the coordinator", options_.name,
               OfferText(options_), options_.endpoint,
               options_.security.enabled() ? " with CURVE" : "");
  for (int i = 0; i < options_.threads; ++i) threads_.emplace_back([this] { TrainerThread(); });

  double last_heartbeat = 0;
  // The first heartbeat registers us, and nothing is assigned before it: it goes now, not
  // after the first wait for a message.
  BeatIfDue(socket, options_.clock(), &last_heartbeat);
  while (!stop.load()) {
    if (auto frame = socket.Receive(20, wake_fd_)) {
      wire::Envelope e;
      if (DecodeEnvelope(*frame, &e) && e.version() == wire::VERSION_CURRENT) Handle(e);
      while (auto more = socket.Receive(0)) {
        wire::Envelope e2;
        if (DecodeEnvelope(*more, &e2) && e2.version() == wire::VERSION_CURRENT) Handle(e2);
      }
    }
    if (wake_fd_ >= 0) {
      uint64_t count = 0;
      [[maybe_unused]] const ssize_t n = read(wake_fd_, &count, sizeof(count));  // clears it
    }
    const double now = options_.clock();
    BeatIfDue(socket, now, &last_heartbeat);
    Flush(socket, now, false);
    bool busy = !unacked_.empty() || !finishing_.empty();
    {
      std::lock_guard<std::mutex> lock(mu_);
      busy = busy || !jobs_.empty() || !pending_.empty();
    }
    if (busy) {
      last_busy_ = now;
      idle_said_ = false;
    }
    NoteContact(now);
    if (options_.exit_when_idle > 0 && now - last_busy_ >= options_.exit_when_idle) {
      spdlog::info("no job for {:.0f} s (--exit-when-idle): leaving", now - last_busy_);
      break;
    }
  }
  // Stop the trainers, then send what they produced.
  {
    std::lock_guard<std::mutex> lock(mu_);
    shutting_down_ = true;
    for (auto& [id, job] : jobs_) job->stop = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) t.join();
  threads_.clear();
  Flush(socket, options_.clock(), true);
  // Leave once the coordinator has committed what we sent, or after a grace period: what is
  // still unacknowledged then is rerun elsewhere, not lost.
  const double deadline = options_.clock() + options_.leave_grace_seconds;
  while (!unacked_.empty() && options_.clock() < deadline) {
    if (auto frame = socket.Receive(50)) {
      wire::Envelope e;
      if (DecodeEnvelope(*frame, &e) && e.has_ack()) unacked_.erase(e.ack().batch_seq());
    }
  }
  // Say so: the coordinator queues the jobs we held again now, not after missed heartbeats.
  wire::Envelope goodbye;
  goodbye.mutable_goodbye()->set_worker(options_.name);
  socket.SetLinger(500);  // delivered if the coordinator is there; no long wait if not
  socket.Send(EncodeEnvelope(goodbye));
  return Status::Ok();
}

}  // namespace mcsweep
