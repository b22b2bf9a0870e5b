"""mcsweep from Python: submit sweeps, follow them, and read their results as pandas DataFrames,
from a coordinator over its protocol (proto/mcsweep.proto: one serialized Envelope per ZeroMQ
frame, a DEALER socket to the coordinator's ROUTER) or straight from a results database file.

    from mcsweep.client import Client

    with Client("tcp://127.0.0.1:5555") as c:   # or Client(db="mcsweep.db"), Client() for
        sweep = c.submit("sweep.yaml")          # this user's coordinator on this machine
        c.wait(sweep)
        jobs = c.results(sweep)                 # a row per job, a column per parameter
        curve = c.episodes(int(jobs.job_id[0])) # a row per episode, metric.NAME columns

Ask and tell: a loop of one's own takes the jobs of a program's sweep and tells their episodes:

    from mcsweep.client import Study

    study = Study(sweep=1)                      # a coordinator, as Client takes it
    while (job := study.ask()) is not None:     # None: nothing queued now
        rewards = train(job.params, job.seed, job.episodes)
        study.tell(job, [{"episode": i, "reward": r, "steps": 200} for i, r in enumerate(rewards)])

Needs Debian's python3-zmq, python3-protobuf and python3-pandas (a database alone needs no zmq).
Without CURVE keys only: a coordinator reached over TCP with keys is for the mcsweep binary.
"""
import json
import os
import sqlite3
import struct
import time

import pandas as pd

from mcsweep import mcsweep_pb2

# The job statuses as the protocol names them (its JobStatusCode: JOB_QUEUED is "queued"), in
# the order `mcsweep status` shows them; the binary's own table and this are held equal.
JOB_STATUSES = [name[len("JOB_"):].lower() for name in mcsweep_pb2.JobStatusCode.keys()]
STATUS_COLUMNS = (["sweep_id", "name", "algorithm"] + JOB_STATUSES +
                  ["episodes_stored", "episodes_total"])
EPISODE_COLUMNS = ["episode", "total_reward", "steps", "reached_goal", "epsilon", "seconds",
                   "eval_reward"]
JOB_COLUMNS = ["job_id", "seed", "status", "episodes", "final_moving_average", "best_reward",
               "last_eval", "seconds", "attempts", "worker", "error"]


class McsweepError(RuntimeError):
    """The coordinator refused a request (its message says why), or did not answer."""


def private_endpoint():
    """This user's coordinator on this machine, as `mcsweep coordinator` with no --bind binds."""
    directory = os.environ.get("MCSWEEP_RUNTIME_DIR")
    if not directory:
        runtime = os.environ.get("XDG_RUNTIME_DIR")
        directory = (os.path.join(runtime, "mcsweep") if runtime
                     else "/tmp/mcsweep-%d" % os.geteuid())
    return "ipc://" + os.path.join(directory, "coordinator.ipc")


def _with_params(rows):
    """Rows with a params JSON text: the parameters spread into columns of their own."""
    frame = pd.DataFrame(rows)
    if frame.empty:
        return frame
    params = pd.DataFrame([json.loads(p) for p in frame.pop("params_json")])
    taken = set(frame.columns)
    params.columns = ["param_" + c if c in taken else c for c in params.columns]
    return pd.concat([frame[["job_id"]], params, frame.drop(columns=["job_id"])], axis=1)


def _with_metrics(rows):
    """Episode rows with a metrics dict: each metric a column `metric.NAME`."""
    frame = pd.DataFrame([{k: v for k, v in r.items() if k != "metrics"} for r in rows],
                         columns=EPISODE_COLUMNS)
    metrics = pd.DataFrame([r["metrics"] for r in rows])
    if not metrics.empty and len(metrics.columns):
        metrics.columns = ["metric." + c for c in metrics.columns]
        frame = pd.concat([frame, metrics], axis=1)
    return frame


class _Coordinator:
    def __init__(self, endpoint, timeout):
        import zmq  # only for a coordinator
        self.pb = mcsweep_pb2
        self.timeout_ms = int(timeout * 1000)
        self.socket = zmq.Context.instance().socket(zmq.DEALER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(endpoint)
        self.endpoint = endpoint

    def ask(self, fill):
        """Sends the request `fill` writes into an Envelope; the reply, or McsweepError."""
        envelope = self.pb.Envelope()
        envelope.version = self.pb.VERSION_CURRENT
        fill(envelope)
        self.socket.send(envelope.SerializeToString())
        if not self.socket.poll(self.timeout_ms):
            raise McsweepError("the coordinator at %s did not answer within %g s"
                               % (self.endpoint, self.timeout_ms / 1000))
        reply = self.pb.Envelope()
        reply.ParseFromString(self.socket.recv())
        if reply.HasField("error"):
            raise McsweepError("coordinator: " + reply.error.message)
        return reply

    def close(self):
        self.socket.close()

    def submit(self, text, file_name, new):
        def fill(e):
            e.submit.spec_yaml = text
            e.submit.file_name = file_name
            e.submit.force_new = new
        return self.ask(fill).submit_reply.sweep_id

    def status(self, sweep_id):
        reply = self.ask(lambda e: setattr(e.status_query, "sweep_id", sweep_id)).status_reply
        return [{c: getattr(s, c) for c in STATUS_COLUMNS} for s in reply.sweeps]

    def results(self, sweep_id):
        # Page by page: a coordinator sends at most 20,000 positions' jobs a reply.
        jobs, start = [], 0
        for _ in range(500):
            def fill(e, start=start):
                e.results_query.sweep_id = sweep_id
                e.results_query.from_index = start
            reply = self.ask(fill).results_reply
            jobs.extend(reply.jobs)
            if reply.next_index <= start:
                break
            start = reply.next_index
        rows = []
        for j in jobs:
            row = {c: getattr(j, c) for c in JOB_COLUMNS if c != "last_eval"}
            row["last_eval"] = j.last_eval if j.HasField("last_eval") else float("nan")
            row["params_json"] = j.params_json
            for m in j.final_metrics:
                row["final_" + m.name] = m.value
            # The sweep's objective, as the coordinator scored it (its first, where several).
            row["score"] = j.scores[0] if len(j.scores) else float("nan")
            rows.append(row)
        return rows

    def episodes(self, job_id):
        rows, start = [], 0
        while start >= 0:
            def fill(e, start=start):
                e.episodes_query.job_id = job_id
                e.episodes_query.from_episode = start
                e.episodes_query.limit = 20000
            reply = self.ask(fill).episodes_reply
            for ep in reply.episodes:
                row = {c: getattr(ep, c) for c in EPISODE_COLUMNS}
                row["metrics"] = {m.name: m.value for m in ep.metrics}
                rows.append(row)
            start = reply.next_episode
        return rows

    def cancel(self, sweep_id):
        reply = self.ask(lambda e: setattr(e.cancel, "sweep_id", sweep_id)).cancel_reply
        return reply.cancelled, reply.stopping

    def ask_job(self, sweep_id):
        reply = self.ask(lambda e: setattr(e.ask, "sweep_id", sweep_id)).ask_reply
        return None if reply.none else AskedJob(reply)

    def tell(self, job, episodes):
        reply = None
        for start in range(0, max(len(episodes), 1), TELL_CHUNK):
            def fill(e, chunk=episodes[start:start + TELL_CHUNK]):
                e.tell.job_id = job.job_id
                e.tell.attempt = job.attempt
                e.tell.ticket = job.ticket
                for row in chunk:
                    ep = e.tell.episodes.add()
                    ep.episode = int(row["episode"])
                    ep.total_reward = float(row["reward"])
                    ep.steps = int(row["steps"])
                    ep.epsilon = float("nan")  # a program's episode has none
                    ep.eval_reward = float("nan")
                    for name, value in row.get("metrics", {}).items():
                        m = ep.metrics.add()
                        m.name = name
                        m.value = float(value)
            reply = self.ask(fill).tell_reply
        return reply.episodes, reply.done


# The episodes one tell carries (a job's may come in several).
TELL_CHUNK = 10000


class AskedJob:
    """A job of a program's sweep taken by ask: what its program would get (job_id, sweep_id,
    seed, episodes, params), and what its tell shows (attempt, ticket)."""

    def __init__(self, reply):
        params = json.loads(reply.params_json)
        self.episodes = int(params.pop("episodes"))
        self.params = params
        self.job_id = reply.job_id
        self.sweep_id = reply.sweep_id
        self.seed = reply.seed
        self.attempt = reply.attempt
        self.ticket = reply.ticket
        self.timeout = reply.timeout_seconds


def _read_artifact(job_id, blob):
    """A program's agent from a stored model (worker/models/program_artifact.h, in the checkpoint
    container of worker/checkpoint.h): (its file name, its bytes), each field bounded, the
    checksum checked."""
    def fnv1a(data):
        h = 0xcbf29ce484222325
        for c in data:
            h = ((h ^ c) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
        return h

    def bad(why):
        return McsweepError("job %d: its stored model %s" % (job_id, why))

    if len(blob) < 28 or blob[:8] != b"MCSWCKP1":
        raise bad("is not one (no magic)")
    if fnv1a(blob[:-8]) != struct.unpack("<Q", blob[-8:])[0]:
        raise bad("is corrupt (checksum)")
    at = 8
    version, kind_size = struct.unpack_from("<II", blob, at)
    at += 8
    if version != 1 or blob[at:at + kind_size] != b"model":
        raise bad("is not a model of format version 1")
    at += kind_size + 8  # its payload's length, checked by the checksum
    end = len(blob) - 8

    def take_bytes(at, most):
        if at + 8 > end:
            raise bad("is truncated")
        (n,) = struct.unpack_from("<Q", blob, at)
        if n > most or at + 8 + n > end:
            raise bad("is truncated or corrupt")
        return blob[at + 8:at + 8 + n], at + 8 + n

    (model_version,) = struct.unpack_from("<I", blob, at)
    algorithm, at = take_bytes(at + 4, 64)
    if model_version != 1 or algorithm != b"program":
        raise bad("is a %s agent, not a program's file: mcsweep export-model %d --format onnx "
                  "or npz writes it" % (algorithm.decode("ascii", "replace"), job_id))
    name, at = take_bytes(at, 255)
    at += 1 + 8  # whether it is a checkpoint, and the episodes it follows
    data, at = take_bytes(at, 8 << 20)
    return name.decode("utf-8", "replace"), data


class _Database:
    def __init__(self, path):
        if not os.path.isfile(path):
            raise McsweepError("no database file %s" % path)
        self.db = sqlite3.connect("file:%s?mode=ro" % path, uri=True)

    def close(self):
        self.db.close()

    def status(self, sweep_id):
        # Each status's count, its name bound as a parameter.
        sql = ("SELECT s.id, s.name, s.algorithm, %s, sum(j.episodes), "
               "count(j.id) * s.episodes_per_job FROM sweeps s LEFT JOIN jobs j "
               "ON j.sweep_id = s.id %s GROUP BY s.id ORDER BY s.id"
               % (", ".join("sum(j.status = ?)" for _ in JOB_STATUSES),
                  "WHERE s.id = ?" if sweep_id else ""))
        args = tuple(JOB_STATUSES) + ((sweep_id,) if sweep_id else ())
        rows = self.db.execute(sql, args).fetchall()
        return [dict(zip(STATUS_COLUMNS, r)) for r in rows]

    def results(self, sweep_id):
        sql = ("SELECT id, params, seed, status, episodes, attempts, worker, "
               "coalesce(error, reason) FROM jobs "
               "WHERE sweep_id = ? ORDER BY idx")
        rows = []
        for job_id, params, seed, status, episodes, attempts, worker, error in \
                self.db.execute(sql, (sweep_id,)):
            rewards = [r for (r,) in self.db.execute(
                "SELECT total_reward FROM episodes WHERE job_id = ? ORDER BY episode",
                (job_id,))]
            last_eval = self.db.execute(
                "SELECT eval_reward FROM episodes WHERE job_id = ? AND eval_reward IS NOT NULL "
                "ORDER BY episode DESC LIMIT 1", (job_id,)).fetchone()
            seconds = self.db.execute("SELECT sum(seconds) FROM episodes WHERE job_id = ?",
                                      (job_id,)).fetchone()[0]
            # The mean of the last 100 as the coordinator's own SQL sums it, to the bit.
            final = self.db.execute(
                "SELECT avg(total_reward) FROM (SELECT total_reward FROM episodes WHERE "
                "job_id = ? ORDER BY episode DESC LIMIT 100)", (job_id,)).fetchone()[0]
            finals = {}
            if self._has_metrics():
                finals = {"final_" + name: value for name, value in self.db.execute(
                    "SELECT name, avg(value) FROM episode_metrics WHERE job_id = ? AND "
                    "episode >= ? GROUP BY name ORDER BY name",
                    (job_id, episodes - min(episodes, 100)))}
            rows.append({"job_id": job_id, "seed": seed, "status": status, "episodes": episodes,
                         "score": self._score(job_id),
                         "final_moving_average": final if final is not None else float("nan"),
                         "best_reward": max(rewards) if rewards else float("nan"),
                         "last_eval": last_eval[0] if last_eval else float("nan"),
                         "seconds": seconds or 0.0, "attempts": attempts, "worker": worker or "",
                         "error": error or "", "params_json": params, **finals})
        if not rows and not self.db.execute("SELECT 1 FROM sweeps WHERE id = ?",
                                            (sweep_id,)).fetchone():
            raise McsweepError("no sweep %d" % sweep_id)
        return rows

    def _score(self, job_id):
        """The job's value of its sweep's objective, as the database's job_scores view computes
        it (the one formula mcsweep ranks by); NaN without one, or in a file that predates it."""
        if self.db.execute("SELECT 1 FROM sqlite_master WHERE type = 'view' AND "
                           "name = 'job_scores'").fetchone() is None:
            return float("nan")
        row = self.db.execute("SELECT value FROM job_scores WHERE job_id = ? AND position = 0",
                              (job_id,)).fetchone()
        return row[0] if row and row[0] is not None else float("nan")

    def _has_metrics(self):
        return self.db.execute("SELECT 1 FROM sqlite_master WHERE type IN ('table', 'view') AND "
                               "name = 'episode_metrics'").fetchone() is not None

    def artifact(self, job_id):
        row = self.db.execute("SELECT data FROM models WHERE job_id = ?", (job_id,)).fetchone() \
            if self.db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND "
                               "name = 'models'").fetchone() else None
        if row is None:
            raise McsweepError("job %d has no stored model (mcsweep export-model %d says why)"
                               % (job_id, job_id))
        return _read_artifact(job_id, bytes(row[0]))

    def episodes(self, job_id):
        rows = [dict(zip(EPISODE_COLUMNS, r), metrics={}) for r in self.db.execute(
            "SELECT %s FROM episodes WHERE job_id = ? ORDER BY episode"
            % ", ".join(EPISODE_COLUMNS), (job_id,))]
        for row in rows:
            row["reached_goal"] = bool(row["reached_goal"])
            for key in ("epsilon", "eval_reward"):
                if row[key] is None:
                    row[key] = float("nan")
        if self._has_metrics() and rows:
            first = rows[0]["episode"]
            for episode, name, value in self.db.execute(
                    "SELECT episode, name, value FROM episode_metrics WHERE job_id = ? "
                    "ORDER BY episode, name", (job_id,)):
                rows[episode - first]["metrics"][name] = value
        return rows


class Client:
    """A coordinator at `coordinator` (an endpoint; default this user's on this machine), or a
    results database file `db` (read only: submit and cancel need a coordinator)."""

    def __init__(self, coordinator=None, db=None, timeout=10.0):
        if db is not None and coordinator is not None:
            raise ValueError("give a coordinator or a database, not both")
        self._source = (_Database(db) if db is not None
                        else _Coordinator(coordinator or private_endpoint(), timeout))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self._source.close()

    def submit(self, path=None, text=None, new=False):
        """Submits a sweep file (its `path`, or its `text`); returns the sweep's id."""
        if not isinstance(self._source, _Coordinator):
            raise McsweepError("submit needs a coordinator; this client reads a database")
        if text is None:
            with open(path) as f:
                text = f.read()
        return self._source.submit(text, path or "sweep.yaml", new)

    def status(self, sweep_id=0):
        """A row per sweep (every one, or `sweep_id`'s): its jobs by state and its episodes."""
        return pd.DataFrame(self._source.status(sweep_id), columns=STATUS_COLUMNS)

    def wait(self, sweep_id, timeout=3600.0, poll=0.5):
        """Waits until the sweep has nothing queued, running or paused; its status row."""
        deadline = time.monotonic() + timeout
        while True:
            row = self.status(sweep_id).iloc[0]
            if row.queued + row.running + row.paused == 0:
                return row
            if time.monotonic() > deadline:
                raise McsweepError("sweep %d did not end within %g s" % (sweep_id, timeout))
            time.sleep(poll)

    def results(self, sweep_id):
        """A row per job: its id, its parameters (a column each), seed, status and scores; a
        program's metrics as final_NAME (each one's mean over the job's last 100 episodes);
        `score`, its value of the sweep's objective, the figure every view of mcsweep ranks by
        (sort by it, ascending for an objective with mode: min)."""
        return _with_params(self._source.results(sweep_id))

    def episodes(self, job_id):
        """A row per stored episode of the job, in order; a program's metrics as metric.NAME."""
        return _with_metrics(self._source.episodes(job_id))

    def artifact(self, job_id, out=None):
        """A program's job's agent, the file its program named (or its last checkpoint), as it was
        written: (its file name, its bytes); with `out`, also written there. From a database
        only (the protocol carries no models)."""
        if not isinstance(self._source, _Database):
            raise McsweepError("artifact reads a database (Client(db=...)): a coordinator's "
                               "protocol carries no models")
        name, data = self._source.artifact(job_id)
        if out is not None:
            with open(out, "wb") as f:
                f.write(data)
        return name, data

    def cancel(self, sweep_id):
        """Cancels the sweep: (queued jobs cancelled, running jobs told to stop)."""
        if not isinstance(self._source, _Coordinator):
            raise McsweepError("cancel needs a coordinator; this client reads a database")
        return self._source.cancel(sweep_id)


class Study:
    """Ask and tell on sweep `sweep` of a coordinator (as Client takes it): ask() takes its next
    job (None when nothing is queued now), tell(job, episodes) stores its episodes, each a dict
    {"episode": i, "reward": r, "steps": s, "metrics": {...}} as a program prints them."""

    def __init__(self, sweep, coordinator=None, timeout=10.0):
        self.sweep = sweep
        self._coordinator = _Coordinator(coordinator or private_endpoint(), timeout)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self._coordinator.close()

    def ask(self):
        return self._coordinator.ask_job(self.sweep)

    def tell(self, job, episodes):
        """Stores `episodes` (in order; those stored already must come again equal): (episodes
        stored in all, whether the job is done)."""
        return self._coordinator.tell(job, list(episodes))
