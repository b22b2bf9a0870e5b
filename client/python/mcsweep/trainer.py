"""The program side of mcsweep's contract with a user's trainer (docs/programs.md), version 2.

A worker starts the program once per job and writes the job as the first line of its stdin;
the program reports one line per episode on stdout, and may be asked for a checkpoint or told
to stop at a scheduler's rung by later lines on stdin. This module does the reading and
writing; the training is the program's:

    from mcsweep import trainer

    job = trainer.job()                      # blocks for the first line
    # your own: a checkpoint you wrote holds the state and the episodes it has done
    state, first = restore(job.resume) if job.resume else (fresh(job.seed, job.params), 0)
    for episode in range(first, job.episodes):
        reward, steps = train_one_episode(state)
        trainer.report(episode, reward, steps, loss=state.loss)
        if trainer.checkpoint_due(episode):
            path = save(state, job.checkpoint_dir)
            trainer.saved(path, episode)
        if trainer.stop_here(episode):
            break
    trainer.artifact(save_agent(state, "agent.pt"), episode)   # what the sweep keeps of it

Only the standard library; safe from one thread (control lines are read on a thread of its own).
"""
import json
import sys
import threading

PROTOCOL_VERSION = 2
# The versions whose job lines this helper reads (1 has no resources).
READS = (1, 2)


class Job:
    """The job as the worker described it."""

    def __init__(self, line):
        data = json.loads(line)
        if data.get("version") not in READS:
            raise ValueError("mcsweep protocol version %r; this helper reads versions %s"
                             % (data.get("version"), ", ".join(map(str, READS))))
        self.job_id = data["job_id"]
        self.sweep_id = data["sweep_id"]
        self.seed = data["seed"]
        self.episodes = data["episodes"]
        self.params = data["params"]
        self.resume = data["resume"]
        self.checkpoint_dir = data["checkpoint_dir"]
        # What it holds on its worker (version 2): its CPUs (count, and the cores it is pinned
        # to, empty when not), GPUs (as CUDA_VISIBLE_DEVICES numbers them) and memory bound.
        resources = data.get("resources") or {}
        self.cpus = resources.get("cpus", 1)
        self.cpu_ids = resources.get("cpu_ids", [])
        self.gpus = resources.get("gpus", [])
        self.memory_mib = resources.get("memory_mib")


class _Control:
    """What the worker asks after the job line: a checkpoint, a rung to stop at."""

    def __init__(self, stream):
        self.lock = threading.Lock()
        self.checkpoint = False
        self.stop_after = None
        self.thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self.thread.start()

    def _read(self, stream):
        for line in stream:
            try:
                message = json.loads(line)
            except ValueError:
                continue
            with self.lock:
                if message.get("checkpoint") is True:
                    self.checkpoint = True
                if isinstance(message.get("stop_after"), int):
                    self.stop_after = message["stop_after"]


_job = None
_control = None
_out = sys.stdout


def job():
    """The job: read once from the first line of stdin, then the control lines in the background.
    """
    global _job, _control
    if _job is None:
        line = sys.stdin.readline()
        if not line:
            raise RuntimeError("no job on stdin: is this run by an mcsweep worker?")
        _job = Job(line)
        _control = _Control(sys.stdin)
    return _job


def _write(message):
    _out.write(json.dumps(message, allow_nan=False) + "\n")
    _out.flush()


def report(episode, reward, steps, **metrics):
    """Reports episode `episode` (0-based, in order): its total reward, its steps, and any named
    metrics (numbers), each stored with the episode."""
    line = {"episode": int(episode), "reward": float(reward), "steps": int(steps)}
    if metrics:
        line["metrics"] = {str(k): float(v) for k, v in metrics.items()}
    _write(line)


def saved(path, episode):
    """Says a checkpoint of the state after `episode` is complete at `path` (inside the job's
    directory): a job given again resumes from it."""
    _write({"checkpoint": str(path), "episode": int(episode)})


def artifact(path, episode):
    """Says the trained agent after `episode` is complete at `path` (inside the job's directory,
    at most 8 MiB less 4 KiB): the file the sweep keeps of the job, by its `models:` rule, for
    `mcsweep export-model JOB --out FILE` to write back as it is. The latest one named counts;
    with none, the job's last checkpoint is kept instead."""
    _write({"artifact": str(path), "episode": int(episode)})


def checkpoint_due(episode):
    """Whether to write a checkpoint after `episode`: the worker asked for one, or `episode` is
    the rung the job stops at."""
    with _control.lock:
        due = _control.checkpoint or _control.stop_after == episode + 1
        _control.checkpoint = False
    return due


def stop_here(episode):
    """Whether the job ends after `episode` (a scheduler's rung)."""
    with _control.lock:
        return _control.stop_after is not None and episode + 1 >= _control.stop_after
