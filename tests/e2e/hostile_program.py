"""A user's program that breaks the contract as its `mode` parameter says, for the tests that
each such program fails its own job and the worker goes on. `ok` keeps to it; `ignores_stop`
keeps to it but runs past a scheduler's rung; `random` keeps to it but is not deterministic."""
import json
import os
import sys
import time

job = json.loads(sys.stdin.readline())
mode = job["params"]["mode"]
out = sys.stdout


def episode(i):
    out.write(json.dumps({"episode": i, "reward": -float(i), "steps": 1 + i}) + "\n")
    out.flush()


if mode == "garbage":
    out.write("this is not json\n")
    out.flush()
    time.sleep(30)
elif mode == "huge_line":
    block = "x" * (1 << 20)
    for _ in range(100):  # 100 MiB, and no newline
        out.write(block)
    out.flush()
    time.sleep(30)
elif mode == "flood":
    pad = " " * ((1 << 20) - 200)
    for i in range(job["episodes"]):
        out.write('{"episode": %d, "reward": 0, "steps": 1}%s\n' % (i, pad))
    out.flush()
elif mode == "silent":
    time.sleep(3600)
elif mode == "fork_bomb":
    # Forks without end, as far as the worker can tell; bounded here all the same (a test's loops
    # are), at 2,000 children and 60 s. Says on stderr how many forks succeeded.
    forked = 0
    deadline = time.monotonic() + 60
    while forked < 2000 and time.monotonic() < deadline:
        try:
            if os.fork() == 0:
                time.sleep(60)
                os._exit(0)
            forked += 1
        except OSError:
            time.sleep(0.01)
        sys.stderr.write("forks: %d\n" % forked)
        sys.stderr.flush()
    time.sleep(60)
elif mode == "exit1":
    sys.stderr.write("something went wrong at the start\n")
    sys.exit(1)
elif mode == "out_of_order":
    episode(0)
    episode(2)
    time.sleep(30)
elif mode == "random":  # not deterministic: another reward every run
    import random
    for i in range(job["episodes"]):
        out.write(json.dumps({"episode": i, "reward": random.random(), "steps": 1}) + "\n")
        out.flush()
        time.sleep(job["params"].get("sleep", 0))
elif mode in ("ok", "ignores_stop"):
    for i in range(job["episodes"]):
        episode(i)
