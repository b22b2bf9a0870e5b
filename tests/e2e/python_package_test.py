#!/usr/bin/python3
"""The Python package (client/python/mcsweep) against a real coordinator and worker on loopback:
a program's sweep submitted from Python, its trainer written with the package's helper
(tests/worker/toy_program.py), waited for, and read back as DataFrames from the coordinator and
from the database file, which must agree; a loop of its own asking for the jobs of a program no
worker runs and telling their episodes (Study); and the committed protobuf module must be what protoc
makes of proto/mcsweep.proto. usage: python_package_test.py MCSWEEP_BINARY SOURCE_DIR"""
import os
import re
import subprocess
import sys
import tempfile
import time

import shutil  # noqa: E402

binary, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
# Installed as a user would, with Debian's pip and nothing fetched (a copy: setuptools writes its
# build files beside the sources).
installed = tempfile.mkdtemp()
shutil.copytree(os.path.join(source, "client", "python"), os.path.join(installed, "src"),
                ignore=shutil.ignore_patterns("__pycache__"))
subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                "--no-build-isolation", "--no-index", "--target", os.path.join(installed, "site"),
                os.path.join(installed, "src")], check=True,
               env=dict(os.environ, PIP_ROOT_USER_ACTION="ignore"))
sys.path.insert(0, os.path.join(installed, "site"))
from mcsweep.client import Client, McsweepError, Study  # noqa: E402
import mcsweep  # noqa: E402

failures = []


def check(condition, what):
    if not condition:
        failures.append(what)
        print("FAILED: " + what)


with tempfile.TemporaryDirectory() as tmp:
    # The generated module is protoc's of the .proto, byte for byte: it cannot go stale.
    subprocess.run(["protoc", "--python_out=" + tmp, "-I", os.path.join(source, "proto"),
                    os.path.join(source, "proto", "mcsweep.proto")], check=True)
    with open(os.path.join(tmp, "mcsweep_pb2.py"), "rb") as made, \
            open(os.path.join(source, "client", "python", "mcsweep", "mcsweep_pb2.py"), "rb") as kept:
        check(made.read() == kept.read(), "client/python/mcsweep/mcsweep_pb2.py is protoc's output "
              "(regenerate it: protoc --python_out=client/python/mcsweep -I proto "
              "proto/mcsweep.proto)")

    db = os.path.join(tmp, "r.db")
    coordinator = subprocess.Popen([binary, "coordinator", "--db", db, "--bind",
                                    "tcp://127.0.0.1:*"], stdout=subprocess.PIPE,
                                   stderr=subprocess.DEVNULL, text=True)
    worker = None
    try:
        endpoint = ""
        for _ in range(100):
            line = coordinator.stdout.readline()
            m = re.match(r"listening on (\S+)", line)
            if m:
                endpoint = m.group(1)
                break
        check(endpoint.startswith("tcp://127.0.0.1:"), "the coordinator says where it listens")
        toy = ("toy=MCSWEEP_PYTHON=%s /usr/bin/python3 %s"
               % (os.path.join(source, "client", "python"),
                  os.path.join(source, "tests", "worker", "toy_program.py")))
        worker = subprocess.Popen([binary, "worker", "--connect", endpoint, "--threads", "2",
                                   "--program", toy], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        sweep_text = ("name: from-python\nalgorithm: program\nprogram: toy\nepisodes: 30\n"
                      "seeds: [1, 2]\nparameters:\n  scale: [0.5, 2]\n  artifact: 1\n")
        with Client(endpoint) as client:
            sweep = client.submit(text=sweep_text)
            check(sweep == 1, "submit gives the sweep's id")
            row = client.wait(sweep, timeout=60)
            check(row.done == 4 and row.failed == 0, "the four jobs are done: %s %s" % (row.to_dict(), client.results(sweep).error.tolist()))
            jobs = client.results(sweep)
            check(list(jobs.columns[:5]) == ["job_id", "artifact", "param_episodes", "scale",
                                             "seed"],
                  "results: the parameters as columns: %s" % list(jobs.columns))
            check(sorted(jobs.scale.tolist()) == [0.5, 0.5, 2.0, 2.0], "the jobs' scales")
            curve = client.episodes(int(jobs.job_id[0]))
            check(len(curve) == 30 and curve.episode.tolist() == list(range(30)),
                  "thirty episodes in order")
            check("metric.total" in curve.columns and
                  abs(curve["metric.total"].iloc[-1] - curve.total_reward.sum()) < 1e-9,
                  "the program's metric, by name: its running total")
            try:
                client.submit(text="name: x\nalgorithm: program\nprogram: 'a b'\nepisodes: 1\n")
                check(False, "a bad sweep is refused")
            except McsweepError as e:
                check("program: expected a program's name" in str(e), "its message: %s" % e)
            from_coordinator = (client.status(), jobs, curve)

        with Client(db=db) as local:
            status, jobs2, curve2 = local.status(), local.results(sweep), \
                local.episodes(int(jobs.job_id[0]))
            # Each job's agent, the file its program named, as it was written.
            first = jobs[jobs.seed == 1].sort_values("scale").iloc[0]
            saved = os.path.join(tmp, "agent.txt")
            name, data = local.artifact(int(first.job_id), out=saved)
            check(name == "agent-1.txt" and
                  data == b"agent of seed 1, scale 0.5, after 30 episodes\n",
                  "artifact: the program's file, as written: %r %r" % (name, data))
            with open(saved, "rb") as f:
                check(f.read() == data, "artifact(out=...) writes it")
            try:
                local.artifact(999)
                check(False, "no model for an unknown job")
            except McsweepError as e:
                check("job 999 has no stored model" in str(e), "its message: %s" % e)
        for column in ("sweep_id", "name", "algorithm", "done", "episodes_stored"):
            check(status[column].tolist() == from_coordinator[0][column].tolist(),
                  "status from the file and from the coordinator agree on " + column)
        check("final_total" in from_coordinator[1].columns, "results: the program's metric")
        for column in ("job_id", "scale", "seed", "status", "episodes", "final_moving_average",
                       "final_total", "score"):
            check(jobs2[column].tolist() == from_coordinator[1][column].tolist(),
                  "results from the file and from the coordinator agree on " + column)
        # The sweep's objective is reward over 100 episodes: its score is final_ma100, to the bit,
        # from the database's job_scores view as from the coordinator.
        check(jobs2["score"].tolist() == jobs2["final_moving_average"].tolist(),
              "the score is the objective's: the final moving average")
        check(curve2.drop(columns=["seconds"]).equals(from_coordinator[2].drop(columns=["seconds"])),
              "episodes from the file and from the coordinator agree")
        # Ask and tell: a program no worker runs, its jobs taken by this loop.
        with Client(endpoint) as client:
            asked = client.submit(text="name: asked\nalgorithm: program\nprogram: mine\n"
                                  "episodes: 5\nparameters:\n  x: [1.5, 2.5]\n")
        with Study(asked, coordinator=endpoint) as study:
            told = []
            for _ in range(5):
                job = study.ask()
                if job is None:
                    break
                episodes = [{"episode": i, "reward": -job.params["x"] * i, "steps": i,
                             "metrics": {"x": job.params["x"]}} for i in range(job.episodes)]
                told.append((job, study.tell(job, episodes)))
            check([t[1] for t in told] == [(5, True), (5, True)],
                  "two jobs asked and told, each done: %s" % [t[1] for t in told])
            check(sorted(t[0].params["x"] for t in told) == [1.5, 2.5], "their parameters")
            try:
                study.tell(told[0][0], [{"episode": 0, "reward": 0, "steps": 0}])
                check(False, "a done job's ticket is spent")
            except McsweepError as e:
                check("not asked for with that ticket" in str(e), "its message: %s" % e)
        with Client(endpoint) as client:
            check(client.status(asked).done.tolist() == [2], "the asked sweep is done")
            rewards = client.episodes(int(told[0][0].job_id)).total_reward.tolist()
            check(rewards == [-told[0][0].params["x"] * i for i in range(5)],
                  "its episodes as told: %s" % rewards)
    finally:
        for p in (worker, coordinator):
            if p is not None:
                p.kill()
                p.wait()

check(mcsweep.__file__.startswith(os.path.join(installed, "site")), "the installed package is used")
# The helper's own example uses only what a job has.
from mcsweep import trainer  # noqa: E402
example_job = trainer.Job('{"version": 1, "job_id": 1, "sweep_id": 1, "seed": 0, "episodes": 3, '
                          '"params": {}, "resume": null, "checkpoint_dir": "/tmp"}')
for attribute in sorted(set(re.findall(r"\bjob\.(\w+)", trainer.__doc__))):
    check(hasattr(example_job, attribute), "trainer's docstring uses job.%s, which a Job has" % attribute)
for function in sorted(set(re.findall(r"\btrainer\.(\w+)\(", trainer.__doc__))):
    check(callable(getattr(trainer, function, None)),
          "trainer's docstring calls trainer.%s, which it has" % function)
shutil.rmtree(installed)
print("python package: %d failed" % len(failures))
sys.exit(1 if failures else 0)
