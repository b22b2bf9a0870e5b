"""A user's program that breaks the contract as its `mode` parameter says, for the tests that
each such program fails its own job and the worker goes on. `ok` keeps to it; `ignores_stop`
keeps to it but runs past a scheduler's rung; `random` keeps to it but is not deterministic;
`stubborn` keeps to it but ignores SIGTERM and never exits."""
import json
import os
import signal
import sys
import time

job = json.loads(sys.stdin.readline())
mode = job["params"]["mode"]
out = sys.stdout


def episode(i):
    out.write(json.dumps({"episode": i, "reward": -float(i), "steps": 1 + i}) + "\n")
    out.flush()


def write_utf8(stream, text):
    """`text` as UTF-8 whatever the locale says."""
    stream.flush()
    stream.buffer.write(text.encode("utf-8"))
    stream.flush()


def announce(path, after):
    out.write(json.dumps({"checkpoint": path, "episode": after}) + "\n")
    out.flush()


# Outside the job's directory (the worker's directory for all its jobs), where no checkpoint may
# be read from.
OUTSIDE = os.path.join(os.path.dirname(os.getcwd()), "outside-%d" % job["job_id"])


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
elif mode == "utf8_stderr":  # UTF-8 that a cut at 1,000 bytes splits inside a character
    write_utf8(sys.stderr, "\u2588" * 2000 + "xy\n")
    sys.exit(1)
elif mode == "raw_stderr":  # bytes that are not UTF-8 at all
    sys.stderr.buffer.write(b"bad \xff\xfe bytes\n")
    sys.stderr.flush()
    sys.exit(1)
elif mode == "utf8_metric":  # 63 letters and an e-acute: the 64th byte is inside it
    name = "a" * 63 + "\u00e9"
    write_utf8(out, json.dumps({"episode": 0, "reward": 0, "steps": 1, "metrics": {name: 1}},
                               ensure_ascii=False) + "\n")
    time.sleep(30)
elif mode == "utf8_key":
    write_utf8(out, json.dumps({"episode": 0, "reward": 0, "steps": 1, "b" * 63 + "\u00e9": 1},
                               ensure_ascii=False) + "\n")
    time.sleep(30)
elif mode == "utf8_line":  # not JSON, and not ASCII
    write_utf8(out, "\u2588" * 100 + "\n")
    time.sleep(30)
elif mode == "fifo_checkpoint":  # opening a FIFO for reading waits for a writer
    episode(0)
    os.mkfifo("ck")
    announce("ck", 0)
    time.sleep(30)
elif mode == "link_checkpoint":  # a link to a file outside the job's directory
    episode(0)
    with open(OUTSIDE, "w") as f:
        f.write("SECRET")
    os.symlink(OUTSIDE, "ck")
    announce("ck", 0)
    time.sleep(30)
elif mode == "dir_link_checkpoint":  # a regular file, reached through a linked directory
    episode(0)
    os.makedirs(OUTSIDE, exist_ok=True)
    with open(os.path.join(OUTSIDE, "ck"), "w") as f:
        f.write("SECRET")
    os.symlink(OUTSIDE, "sub")
    announce("sub/ck", 0)
    time.sleep(30)
elif mode == "swap_checkpoint":
    # A child swaps `ck` between a regular file, a FIFO and a link to a file outside, by link and
    # rename, while the program announces it after every episode: whatever the worker opens is
    # what it checks and reads. Bounded: 30 s, or its parent gone.
    with open(OUTSIDE, "w") as f:
        f.write("SECRET")
    if os.fork() == 0:
        deadline = time.monotonic() + 30
        n = 0
        while time.monotonic() < deadline and os.getppid() != 1:
            tmp = "ck.tmp"
            kind = n % 3
            if kind == 0:
                with open(tmp, "w") as f:
                    f.write("state %d" % n)
            elif kind == 1:
                os.mkfifo(tmp)
            else:
                os.symlink(OUTSIDE, tmp)
            os.rename(tmp, "ck")
            n += 1
        os._exit(0)
    for i in range(job["episodes"]):
        episode(i)
        announce("ck", i)
    time.sleep(30)
elif mode == "stubborn":
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    episode(0)
    for _ in range(3600):  # an hour, as far as the worker can tell
        time.sleep(1)
