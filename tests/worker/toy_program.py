"""A toy trainer of one's own, for the tests of running programs: its numbers follow from its
seed and parameters alone; it checkpoints its state (the episode count and a running total) as
JSON and resumes from it."""
import json
import os
import random
import sys
import time

sys.path.insert(0, os.environ["MCSWEEP_PYTHON"])
from mcsweep import trainer  # noqa: E402

job = trainer.job()
state = {"next": 0, "total": 0.0}
if job.resume:
    with open(job.resume) as f:
        state = json.load(f)
for episode in range(state["next"], job.episodes):
    time.sleep(job.params.get("sleep", 0))
    rng = random.Random(job.seed * 1000003 + episode)
    reward = -100.0 * job.params["scale"] + rng.random()
    state["total"] += reward
    state["next"] = episode + 1
    trainer.report(episode, reward, 10 + episode, total=state["total"])
    if trainer.checkpoint_due(episode):
        path = os.path.join(job.checkpoint_dir, "state-%d.json" % episode)
        with open(path, "w") as f:
            json.dump(state, f)
        trainer.saved(path, episode)
    if trainer.stop_here(episode):
        break
# Its agent, when asked: a file whose bytes follow from the job alone (and `artifact_pad` bytes
# more, to pass a bound), named by an artifact line; or a checkpoint after its last episode,
# which is what is kept when no artifact is named.
if job.params.get("artifact", 0):
    with open("agent-%d.txt" % job.seed, "w") as f:
        f.write("agent of seed %d, scale %g, after %d episodes\n%s"
                % (job.seed, job.params["scale"], state["next"],
                   "x" * int(job.params.get("artifact_pad", 0))))
    trainer.artifact("agent-%d.txt" % job.seed, state["next"] - 1)
elif job.params.get("checkpoint_at_end", 0):
    path = os.path.join(job.checkpoint_dir, "final.json")
    with open(path, "w") as f:
        json.dump({"next": state["next"]}, f)
    trainer.saved(path, state["next"] - 1)

