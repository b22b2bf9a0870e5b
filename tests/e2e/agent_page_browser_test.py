#!/usr/bin/env python3
"""Headless Chromium on the page of `mcsweep play --format html`, opened from a file.

usage: agent_page_browser_test.py MCSWEEP_BINARY

A real sweep (Q-learning and A2C, every model kept) gives the agents. Checks, for each: the page
fetches nothing (no resource requests, no src or href attributes); the car moves as it plays
(the scene's pixels change and the step advances), and scrubbing puts it at the step asked; the
policy and value maps are drawn (many colours) with the episode's path, and the value map's
colour scale. The same in the report's section on the best configuration's agent, and on the
dashboard's job page, reached by the link of a job in the
sweep's table: everything it loads comes from the dashboard itself. Every wait is bounded.
"""
import os
import subprocess
import sys
import tempfile
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from browser import shut_down, start_chromedriver, wait_for  # noqa: E402

MCSWEEP = sys.argv[1]
SWEEPS = {
    "qlearning": "name: q\nalgorithm: qlearning\nepisodes: 300\nmodels: all\n"
                 "parameters:\n  bins: 12\n",
    "a2c": "name: a\nalgorithm: a2c\nepisodes: 5\nmax_steps: 400\nmodels: all\n"
           "parameters:\n  actor_hidden: [8]\n  critic_hidden: [8]\n",
}
# The distinct colours on a canvas, sampled on a grid.
COLOURS = """
const c = document.querySelector(arguments[0]);
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
const seen = new Set();
for (let y = 2; y < c.height; y += 6) for (let x = 2; x < c.width; x += 6) {
  const i = 4 * (y * c.width + x); seen.add(d[i] + ',' + d[i + 1] + ',' + d[i + 2]);
}
return seen.size;
"""
# The pure white pixels on a canvas, sampled on the same grid.
WHITE = """
const c = document.querySelector(arguments[0]);
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
let n = 0;
for (let y = 2; y < c.height; y += 6) for (let x = 2; x < c.width; x += 6) {
  const i = 4 * (y * c.width + x); if (d[i] === 255 && d[i + 1] === 255 && d[i + 2] === 255) ++n;
}
return n;
"""
SCENE = ("const c = document.querySelector('canvas.scene');"
         "return c.toDataURL();")


def check(driver, page, algorithm, origin=None):
    if origin is None:
        driver.get("file://" + page)
    wait_for("the view", lambda: driver.js("return !!window.mcsweep"))
    if origin is None:
        assert driver.js("return performance.getEntriesByType('resource').length") == 0
        assert driver.js("return document.querySelectorAll('[src], [href]').length") == 0
    else:
        fetched = driver.js("return performance.getEntriesByType('resource').map(e => e.name)")
        assert fetched and all(f.startswith(origin) for f in fetched), fetched
    steps = driver.js("return Number(document.querySelector('input.scrub').max)")
    assert steps > 10, steps
    first = driver.js(SCENE)
    driver.js("document.querySelector('button.play').click()")
    wait_for("the car to move", lambda: driver.js("return window.mcsweep.step()") > 10)
    assert driver.js(SCENE) != first, "the scene did not change as the car moved"
    driver.js("window.mcsweep.pause(); window.mcsweep.seek(7)")
    assert driver.js("return window.mcsweep.step()") == 7
    readout = driver.js("return document.querySelector('.readout').textContent")
    assert readout.startswith("step 7 of %d" % steps), readout
    for canvas in ("canvas.policy", "canvas.value", "canvas.scale"):
        colours = driver.js(COLOURS, canvas)
        assert colours >= 3, (algorithm, canvas, colours)
    # Each map's axes: position across, velocity up, ticked and titled.
    axes = driver.js(
        "return [...document.querySelectorAll('.map-frame')].map(f => ({"
        "x: [...f.querySelectorAll('.axis.x span')].map(s => s.textContent),"
        "y: [...f.querySelectorAll('.axis.y span')].map(s => s.textContent),"
        "titles: [...f.querySelectorAll('.axis-title')].map(s => s.textContent)}))")
    assert len(axes) == 2, axes
    for axis in axes:
        assert axis["x"] == ["-1.2", "-0.9", "-0.6", "-0.3", "0", "0.3", "0.6"], axis
        assert axis["y"] == ["-0.07", "-0.035", "0", "0.035", "0.07"], axis
        assert axis["titles"] == ["velocity \u2191", "position \u2192"], axis
    # The colour scale's labels, its ends and middle, all with the same decimals.
    labels = driver.js("return document.querySelector('canvas.scale').dataset.labels").split()
    assert len(labels) == 3 and len({len(t.partition(".")[2]) for t in labels}) == 1, labels
    # A Q-table's bins never visited are white on both maps, and the captions say so; a
    # network's every state is learnt.
    white = driver.js(WHITE, "canvas.policy")
    captions = driver.js("return [...document.querySelectorAll('figcaption')].map(c => c.textContent).join(' | ')")
    if algorithm.startswith("qlearning"):
        assert white > 0 and "never reached" in captions, (white, captions)
        assert driver.js(WHITE, "canvas.value") > 0
    else:
        assert "never reached" not in captions, captions
    print("agent page, %s: %d steps, policy map of %d colours, value map of %d" % (
        algorithm, steps, driver.js(COLOURS, "canvas.policy"), driver.js(COLOURS, "canvas.value")))


def artifact_check(driver, tmp, procs):
    """A program's job: its page says the agent is the program's own file, and its link
    downloads that file as the program wrote it."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    toy = ("toy=MCSWEEP_PYTHON=%s /usr/bin/python3 %s"
           % (os.path.join(root, "client", "python"),
              os.path.join(root, "tests", "worker", "toy_program.py")))
    spec, db = os.path.join(tmp, "program.yaml"), os.path.join(tmp, "program.db")
    with open(spec, "w") as f:
        f.write("name: p\nalgorithm: program\nprogram: toy\nepisodes: 4\nseeds: [3]\n"
                "parameters:\n  scale: 1\n  artifact: 1\n")
    subprocess.run([MCSWEEP, "run", spec, "--db", db, "--program", toy], check=True, timeout=120,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    dash = subprocess.Popen([MCSWEEP, "dashboard", "--db", db, "--listen", "127.0.0.1:0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    procs.append(dash)
    url = dash.stdout.readline().split(" on ", 1)[1].strip()
    driver.get(url + "job?id=1")
    shown = wait_for("the artifact's link", lambda: driver.js(
        "const a = document.getElementById('artifact'); return a ? {href: a.href, text: "
        "a.textContent, message: document.getElementById('message').textContent} : null;"))
    assert shown["text"] == "download agent-3.txt", shown
    assert "its program's own file, agent-3.txt (43 bytes, after episode 3)" in shown["message"], shown
    assert not driver.js("return document.querySelector('canvas.scene')"), "no agent to drive"
    with urllib.request.urlopen(shown["href"], timeout=10) as r:
        body = r.read()
        disposition = r.headers.get("Content-Disposition")
    assert body == b"agent of seed 3, scale 1, after 4 episodes\n", body
    assert disposition == 'attachment; filename="job-1-agent-3.txt"', disposition


def main():
    tmp = tempfile.mkdtemp()
    procs = []
    driver = None
    try:
        pages = {}
        for algorithm, text in SWEEPS.items():
            spec, db = os.path.join(tmp, algorithm + ".yaml"), os.path.join(tmp, algorithm + ".db")
            with open(spec, "w") as f:
                f.write(text)
            subprocess.run([MCSWEEP, "run", spec, "--db", db], check=True, timeout=120,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            pages[algorithm] = os.path.join(tmp, algorithm + ".html")
            subprocess.run([MCSWEEP, "play", "1", "--db", db, "--seed", "5", "--format", "html",
                            "--out", pages[algorithm]], check=True, timeout=60)
        # The report's last section: the best configuration's agent, the same view.
        pages["qlearning report"] = os.path.join(tmp, "report.html")
        subprocess.run([MCSWEEP, "report", "1", "--db", os.path.join(tmp, "qlearning.db"),
                        "--out", pages["qlearning report"]], check=True, timeout=60,
                       stdout=subprocess.DEVNULL)
        chromedriver, driver = start_chromedriver()
        procs.append(chromedriver)
        for algorithm, page in pages.items():
            check(driver, page, algorithm)
        # The dashboard's page of job 1, from the link in the sweep's table of jobs.
        dash = subprocess.Popen([MCSWEEP, "dashboard", "--db", os.path.join(tmp, "a2c.db"),
                                 "--listen", "127.0.0.1:0"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        procs.append(dash)
        line = dash.stdout.readline()
        assert line.startswith("dashboard on http://"), line
        url = line.split(" on ", 1)[1].strip()
        driver.get(url + "?sweep=1")
        wait_for("the job's link", lambda: driver.js(
            "return document.querySelector('#jobs a[href^=\"/job?id=1\"]') !== null"))
        driver.js("document.querySelector('#jobs a[href^=\"/job?id=1\"]').click()")
        wait_for("the job's page", lambda: driver.js("return location.pathname") == "/job")
        check(driver, None, "a2c on the dashboard", origin=url.rstrip("/"))
        artifact_check(driver, tmp, procs)
        print("agent page browser test: ok")
    finally:
        shut_down(driver, procs)


if __name__ == "__main__":
    main()
