#!/usr/bin/env python3
"""Headless Chromium against a real `mcsweep dashboard` while a real sweep runs.

usage: dashboard_browser_test.py MCSWEEP_BINARY

Drives Debian's chromium through chromedriver's W3C WebDriver protocol (plain HTTP on loopback,
no client library). Checks: the sweep is listed, its name (markup) shows as text and runs
nothing; its curve gains points as episodes are stored; a legend click hides a configuration;
the log axis draws values; a PBT sweep's members are drawn with their jumps; off loopback (a network namespace of its own, when root can make one)
the page needs the token. Every wait is bounded.
"""
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from browser import shut_down, start_chromedriver, wait_for  # noqa: E402

MCSWEEP = sys.argv[1]
# Long enough never to end during the test, whatever the machine's speed; stopped at its end.
SWEEP = """name: "<script>window.pwned = 1</script>"
algorithm: a2c
episodes: 100000
max_steps: 200
seeds: [1]
parameters:
  critic_hidden: [[16], [32]]
  scale_inputs: true
  entropy: 0.1
  clip_actions: true
"""


def start_dashboard(db, listen, extra=(), netns=None):
    cmd = [MCSWEEP, "dashboard", "--db", db, "--listen", listen] + list(extra)
    if netns:
        cmd = ["ip", "netns", "exec", netns] + cmd
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    assert line.startswith("dashboard on http://"), (line, p.stderr.read() if p.poll() else "")
    return p, line.split(" on ", 1)[1].strip()


def main():
    tmp = tempfile.mkdtemp()
    db = os.path.join(tmp, "d.db")
    spec = os.path.join(tmp, "s.yaml")
    with open(spec, "w") as f:
        f.write(SWEEP)
    procs = []
    driver = None
    try:
        run = subprocess.Popen([MCSWEEP, "run", spec, "--db", db, "--threads", "2"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        procs.append(run)
        wait_for("the sweep's database", lambda: os.path.exists(db))
        dash, url = start_dashboard(db, "127.0.0.1:0")
        procs.append(dash)
        chromedriver, driver = start_chromedriver()
        procs.append(chromedriver)

        # The sweep is listed; its name is text, and the markup in it ran nothing.
        driver.get(url)
        name = wait_for("the sweeps table", lambda: driver.js(
            "const td = document.querySelector('#sweeps tbody tr td:nth-child(2)');"
            "return td ? td.textContent : null;"))
        assert name == "<script>window.pwned = 1</script>", name
        assert driver.js("return document.querySelectorAll('#sweeps script').length") == 0
        assert driver.js("return window.pwned === undefined") is True

        # Its curves gain points while episodes are stored.
        driver.get(url + "?sweep=1")
        points = ("const p = window.mcsweep.plot(); if (!p) return 0;"
                  "return p.data[1].filter(v => v !== null).length;")
        first = wait_for("a first curve", lambda: driver.js(points))
        later = wait_for("more points", lambda: (lambda n: n if n > first else 0)(driver.js(points)),
                         seconds=30)
        assert later > first, (first, later)
        configs = driver.js("return window.mcsweep.plot().series.filter(s => s.label && "
                            "s.label.startsWith('critic_hidden')).length")
        assert configs == 2, configs
        lags = delivery_lags(driver, url)

        # The parameters against the score: a line per configuration across the axes.
        lines = wait_for("parallel coordinates", lambda: driver.js(
            "return document.querySelectorAll('#parallel polyline').length"))
        assert lines == 2, lines

        # The worst configuration's line still shows on white (contrast at least 3 to 1).
        contrast = driver.js(
            "const lum = c => { const [r, g, b] = c.match(/\\d+/g).map(v => {"
            "  v /= 255; return v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; });"
            "  return 0.2126 * r + 0.7152 * g + 0.0722 * b; };"
            "const strokes = [...document.querySelectorAll('#parallel polyline')].map(l => l.getAttribute('stroke'));"
            "return Math.min(...strokes.map(s => 1.05 / (lum(s) + 0.05)));")
        assert contrast >= 3, contrast
        # A legend click hides that configuration (and only it).
        driver.js("const p = window.mcsweep.plot();"
                  "for (const row of p.root.querySelectorAll('.u-legend .u-series'))"
                  "  if (row.textContent.includes(p.series[1].label))"
                  "    row.querySelector('.u-label').click();")
        shown = ("return window.mcsweep.plot().series.filter(s => "
                 "s.label && s.label.startsWith('critic_hidden') && s.show).length")
        assert driver.js(shown) == 1, "a legend click did not hide its configuration"
        # It stays hidden while the chart takes new episodes: two refreshes later.
        seen = driver.js("return window.mcsweep.refreshes()")
        wait_for("two refreshes", lambda: driver.js("return window.mcsweep.refreshes()") >= seen + 2)
        assert driver.js(shown) == 1, "the hidden configuration came back"

        # The log axis: a log scale, with tick labels drawn.
        driver.js("const s = document.getElementById('yscale'); s.value = 'log';"
                  "s.dispatchEvent(new Event('change'));")
        # Of the values' size as the report draws it (distr 100) for negative rewards, a plain
        # log (3) for positive ones.
        wait_for("a log y axis", lambda: driver.js(
            "const p = window.mcsweep.plot(); return p && [3, 100].includes(p.scales.y.distr);"))
        # uPlot draws on a canvas; the tick labels it drew are kept on the axis.
        ticks = wait_for("log-axis tick labels", lambda: driver.js(
            "const a = window.mcsweep.plot().axes[1]; return a._values && a._values.length ?"
            " a._values.map(String) : null;"))
        assert any(t.strip() for t in ticks), ticks
        drawn = driver.js("return window.mcsweep.plot().data[1].filter(v => v !== null && v !== 0)"
                          ".length")
        assert drawn > 0, "nothing to draw on a log axis"

        # Off loopback (an address in a namespace of our own), every request needs the token.
        netns_check(db, tmp)
        # The live sweep stops here: the scale check measures the dashboard, not a shared CPU.
        run.terminate()
        run.wait(timeout=30)
        scheduler_check(driver, tmp)
        program_metrics_check(driver, tmp)
        pbt_check(driver, tmp)
        front_check(driver, tmp)
        axis_check(driver, tmp)
        opened = scale_check(driver, tmp)
        paged_check(driver, tmp)
        print("dashboard browser test: ok (%d -> %d points); stored episodes reached the page "
              "%.2f to %.2f s after the API first served them; a sweep of 1,000 jobs x 1,000 "
              "episodes opened in %.2f s (from navigation to everything drawn)"
              % (first, later, min(lags), max(lags), opened))
    finally:
        shut_down(driver, procs)


def delivery_lags(driver, url, samples=4):
    """How long after the server first serves a job's new episodes the page has them: the API is
    polled every 20 ms for the running job's episode count, the page for what it holds."""
    def running_job():
        with urllib.request.urlopen(url + "api/sweeps/1", timeout=10) as r:
            jobs = json.loads(r.read())["jobs"]
        return next((j for j in jobs if j["status"] == "running"), None)
    lags = []
    for _ in range(samples):
        job = wait_for("a running job", running_job)
        stored = job["episodes"]
        # The moment the server has episodes past `stored`.
        def newer():
            with urllib.request.urlopen(url + "api/jobs/%d/episodes?after=%d&limit=1"
                                        % (job["id"], stored), timeout=10) as r:
                rows = json.loads(r.read())["episodes"]
            return rows[0]["episode"] + 1 if rows else None
        target = wait_for("a new episode", newer, every=0.02)
        t0 = time.monotonic()
        wait_for("the page to have it", lambda: (driver.js(
            "return window.mcsweep.episodes(%d)" % job["id"]) or 0) >= target, every=0.02)
        lags.append(time.monotonic() - t0)
    assert max(lags) < 10, lags  # a bound only a page that stopped updating misses
    return lags


def run_into(tmp, name, text):
    """`mcsweep run` of the sweep file `text` into a database of its own: its path."""
    spec = os.path.join(tmp, name + ".yaml")
    db = os.path.join(tmp, name + ".db")
    with open(spec, "w") as f:
        f.write(text)
    subprocess.run([MCSWEEP, "run", spec, "--db", db, "--threads", "2"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    return db


def run_and_serve(tmp, name, text):
    """`mcsweep run` of the sweep file `text` into a database of its own, then a dashboard of it:
    (its process, its url, the sweep's reply)."""
    dash, url = start_dashboard(run_into(tmp, name, text), "127.0.0.1:0")
    with urllib.request.urlopen(url + "api/sweeps/1", timeout=10) as r:
        return dash, url, json.loads(r.read())


def scheduler_check(driver, tmp):
    """Under successive halving the chart marks the rungs and a dot where each stopped run ends."""
    dash, url, reply = run_and_serve(
        tmp, "halving",
        "name: halving\nalgorithm: qlearning\nepisodes: 270\nmax_steps: 2000\n"
        "seeds: [1, 2]\nparameters:\n  alpha: [0.1, 0.25, 0.5, 1.0]\n"
        "  gamma: [0.9, 0.99]\nscheduler:\n  type: successive_halving\n"
        "  min_episodes: 10\n  window: 10\n")
    try:
        jobs = reply["jobs"]
        stopped = [j for j in jobs if j["status"] == "stopped"]
        assert stopped, "the scheduler stopped nothing"
        driver.get(url + "?sweep=1")
        marks = wait_for("the rungs drawn", lambda: driver.js(
            "const m = window.mcsweep.marks; return window.mcsweep.plot() && m.rungs.length ?"
            " {rungs: m.rungs, stopped: m.stopped.length} : null;"))
        assert marks["rungs"] == sorted({j["episodes"] for j in stopped}), marks
        assert set(marks["rungs"]) <= {10, 30, 90}, marks
        assert marks["stopped"] == len(stopped), (marks, len(stopped))
        # Each stopped run's dot and curve end at its last episode, not a smoothing window later
        # (the default window is 5 buckets; a bucket is one episode here).
        ends = driver.js(
            "const p = window.mcsweep.plot();"
            "return window.mcsweep.marks.stopped.map(d => ({job: d.job, x: d.x,"
            "  last: Math.max(...p.data[0].filter((x, k) => p.data[d.series][k] !== null))}));")
        episodes = {j["id"]: j["episodes"] for j in jobs}
        for end in ends:
            assert end["x"] < episodes[end["job"]], (end, episodes[end["job"]])
        # A configuration whose every seed stopped: its mean curve ends where they did.
        for group in reply["search"]["best_first"]:
            runs = [j for j in jobs if j["id"] in group]
            if all(j["status"] == "stopped" for j in runs):
                longest = max(j["episodes"] for j in runs)
                drawn_to = max(e["last"] for e in ends if e["job"] in group)
                assert drawn_to < longest, (group, drawn_to, longest)
    finally:
        dash.terminate()
        dash.wait(timeout=10)


def program_metrics_check(driver, tmp):
    """A program's metrics (the shell example's noise and distance) get a column each in the
    jobs table, filled for every job, as `results` prints them."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    example = os.path.join(root, "deploy", "examples", "shell")
    db = os.path.join(tmp, "program.db")
    subprocess.run([MCSWEEP, "run", os.path.join(example, "noisy_quadratic.yaml"), "--db", db,
                    "--threads", "2", "--program",
                    "quadratic=sh " + os.path.join(example, "noisy_quadratic.sh")],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    cli = subprocess.run([MCSWEEP, "results", "1", "--db", db, "--format", "json"], check=True,
                         capture_output=True, text=True, timeout=60)
    distances = sorted(r["final_metrics"]["distance"] for r in json.loads(cli.stdout))
    # Where job 1 ran, as a coordinator keeps it for a job its worker pinned and gave a GPU
    # (tests/e2e/resources_test.cc makes these rows with real workers).
    with sqlite3.connect(db) as conn:
        conn.execute("INSERT INTO job_devices (job_id, devices) VALUES (1, 'cores 0,1, GPU 2')")
    dash, url = start_dashboard(db, "127.0.0.1:0")
    try:
        driver.get(url + "?sweep=1")
        table = wait_for("the program's jobs", lambda: driver.js(
            "const rows = document.querySelectorAll('#jobs tbody tr');"
            "if (rows.length !== 12) return null;"
            "const head = [...document.querySelectorAll('#jobs thead th')].map(t => t.textContent.replace(/ [\\u25b2\\u25bc]$/, ''));"
            "const at = head.indexOf('final_distance');"
            "return {head, distances: at < 0 ? [] : [...rows].map(r => r.children[at].textContent)};"))
        assert "final_distance" in table["head"] and "final_noise" in table["head"], table
        assert sorted(float(d) for d in table["distances"]) == distances, (table, distances)
        # Its worker and devices get columns once a job has them.
        where = driver.js(
            "const head = [...document.querySelectorAll('#jobs thead th')].map(t => t.textContent);"
            "const row = [...document.querySelectorAll('#jobs tbody tr')].find("
            "  r => r.children[0].textContent === '1');"
            "return {head, worker: row.children[head.indexOf('worker')].textContent,"
            "  devices: row.children[head.indexOf('devices')].textContent};")
        assert where["worker"] == "embedded" and where["devices"] == "cores 0,1, GPU 2", where
    finally:
        dash.terminate()
        dash.wait(timeout=10)


def pbt_check(driver, tmp):
    """A population-based training sweep's lineage: a line per member, and a jump for every step
    where a member took another's state."""
    dash, url, reply = run_and_serve(
        tmp, "pbt",
        "name: pbt\nalgorithm: qlearning\nepisodes: 200\nmax_steps: 2000\nseeds: [1]\n"
        "seed: 5\nmethod: pbt\nparameters:\n  alpha: {uniform: [0.05, 0.9]}\n"
        "pbt:\n  population: 4\n  interval: 50\n  window: 20\n  mutations:\n"
        "    alpha: {uniform: [0.05, 0.9]}\n    gamma: [0.9, 0.95, 0.99]\n")
    try:
        lineage = reply["lineage"]
        taken = [s for s in lineage["steps"] if s["from"] is not None]
        assert len(taken) == 3, lineage  # one member of four at each of three generations
        driver.get(url + "?sweep=1")
        drawn = wait_for("the lineage drawn", lambda: driver.js(
            "const l = window.mcsweep.lineage; return l.members ? "
            "{members: l.members, jumps: l.jumps, lines: "
            "document.querySelectorAll('#lineage polyline.member').length} : null;"))
        assert drawn == {"members": 4, "jumps": 3, "lines": 4}, drawn
        # Its curves are members', never labelled by their last parameters; no plot against those.
        labels = wait_for("the members' curves", lambda: driver.js(
            "const p = window.mcsweep.plot(); return p ? p.series.map(s => s.label || '') : null;"))
        named = [l for l in labels if l.startswith("member")]
        assert len(named) == 4 and not any("alpha =" in l for l in labels), labels
        assert driver.js("return document.getElementById('params-view').hidden") is True
        # Round ticks along both axes, not the ends alone: the episodes every 20 or 50 of 200.
        ticks = driver.js(
            "return {x: [...document.querySelectorAll('#lineage text.tick-label.x')].map(t => t.textContent),"
            " y: document.querySelectorAll('#lineage text.tick-label.y').length};")
        assert len(ticks["x"]) >= 4 and all(t.replace(",", "").isdigit() for t in ticks["x"]), ticks
        assert ticks["y"] >= 3, ticks
    finally:
        dash.terminate()
        dash.wait(timeout=10)


def front_check(driver, tmp):
    """Two objectives (reward, and the environment steps it took): the page draws them against
    each other, a point per configuration, and joins the Pareto front results --pareto lists."""
    dash, url, reply = run_and_serve(
        tmp, "front",
        "name: front\nalgorithm: qlearning\nepisodes: 200\nmax_steps: 2000\nseeds: [1]\n"
        "objectives: [{metric: reward}, {metric: env_steps}]\n"
        "parameters:\n  alpha: [0.05, 0.1, 0.25, 0.5, 0.9]\n  gamma: [0.9, 0.99, 1.0]\n")
    try:
        points = reply["pareto"]["points"]
        on_front = [p for p in points if p["front"] == 0]
        assert len(points) == 15 and 1 <= len(on_front) < 15, reply["pareto"]
        cli = subprocess.run([MCSWEEP, "results", "1", "--db", os.path.join(tmp, "front.db"),
                              "--pareto", "--format", "json"], check=True, capture_output=True,
                             text=True, timeout=60)
        rows = json.loads(cli.stdout)
        assert sum(r["front"] == 0 for r in rows) == len(on_front), (rows, on_front)
        driver.get(url + "?sweep=1")
        drawn = wait_for("the front drawn", lambda: driver.js(
            "const f = window.mcsweep.front; return f.points ? {points: f.points, front: f.front, "
            "dots: document.querySelectorAll('#front circle.point').length, lines: "
            "document.querySelectorAll('#front polyline.front').length, links: "
            "document.querySelectorAll('#front a[href^=\"/job?id=\"]').length} : null;"))
        assert drawn == {"points": 15, "front": len(on_front), "dots": 15,
                         "lines": 1 if len(on_front) > 1 else 0, "links": 15}, drawn
        # One seed each: "(1 seed)", never "(1 seeds)".
        labels = wait_for("the curves' legends", lambda: driver.js(
            "const p = window.mcsweep.plot(); return p ? p.series.map(s => s.label || '') : null;"))
        assert any(l.endswith("(1 seed)") for l in labels), labels
        assert not any("(1 seeds)" in l for l in labels), labels
    finally:
        dash.terminate()
        dash.wait(timeout=10)


def axis_check(driver, tmp):
    """The y axis chosen as the report chooses it: Q-learning's curves, from near -20,000 to near
    -200, get a log axis of the reward's size by default in both, drawn the same way (-100 above
    -1,000); the axis title does not overlap its tick labels, in whatever fonts the machine has;
    &y=linear is obeyed; a search of a dozen parameters scrolls its jobs table in its box, never
    the page, at 1,400 pixels."""
    spec = os.path.join(tmp, "decades.yaml")
    db = os.path.join(tmp, "decades.db")
    with open(spec, "w") as f:
        f.write("name: decades\nalgorithm: qlearning\nepisodes: 300\nseeds: [1, 2]\n"
                "parameters:\n  alpha: [0.1, 0.5]\n")
    subprocess.run([MCSWEEP, "run", spec, "--db", db, "--threads", "2"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    report = os.path.join(tmp, "decades.html")
    subprocess.run([MCSWEEP, "report", "1", "--db", db, "--out", report], check=True,
                   stdout=subprocess.DEVNULL, timeout=60)
    with open(report) as f:
        assert "Log scale of the reward's size" in f.read(), "the report chose no log axis"
    dash, url = start_dashboard(db, "127.0.0.1:0")
    try:
        driver.get(url + "?sweep=1")
        axis = wait_for("the chart's default axis", lambda: driver.js(
            "const p = window.mcsweep.plot(); if (!p || !p.axes[1]._values) return null;"
            "const a = p.axes[1], ctx = document.createElement('canvas').getContext('2d');"
            "const r = devicePixelRatio;"
            # The boxes of what uPlot drew, in the fonts it drew them in: the tick labels end
            # ticks + gap left of the axis line; the title, turned a quarter, starts at _lpos.
            "ctx.font = a.font[0];"
            "const widest = Math.max(...a._values.map(t => ctx.measureText(String(t)).width)) / r;"
            "ctx.font = a.labelFont[0];"
            "const m = ctx.measureText(a.label);"
            "const tall = (m.fontBoundingBoxAscent + m.fontBoundingBoxDescent) / r;"
            "const tickRight = a._pos - a.ticks.size - a.gap;"
            "return {distr: p.scales.y.distr, select: document.getElementById('yscale').value,"
            "  better_up: p.valToPos(-100, 'y') < p.valToPos(-1000, 'y'),"
            "  ticks: a._values.map(String), title: [a._lpos + a.labelGap, a._lpos + a.labelGap + tall],"
            "  tick_labels: [tickRight - widest, tickRight], axis: [a._pos - a._size, a._pos],"
            "  note: document.getElementById('chart-note').textContent};"))
        assert axis["select"] == "auto" and axis["distr"] == 100, axis
        assert axis["better_up"], axis
        assert "-1,000" in axis["ticks"], axis
        # The title's box ends before the widest tick label's begins, both inside the axis.
        assert axis["title"][1] <= axis["tick_labels"][0], axis
        assert axis["axis"][0] <= axis["title"][0] and axis["tick_labels"][1] <= axis["axis"][1], axis
        assert "log scale of the reward's size" in axis["note"], axis
        driver.get(url + "?sweep=1&y=linear")
        wait_for("a linear axis when asked", lambda: driver.js(
            "const p = window.mcsweep.plot(); return p && p.scales.y.distr === 1;"))
    finally:
        dash.terminate()
        dash.wait(timeout=10)
    wide = os.path.join(tmp, "wide.yaml")
    wide_db = os.path.join(tmp, "wide.db")
    with open(wide, "w") as f:
        f.write("name: wide\nalgorithm: dqn\nmethod: random\ncount: 4\nseed: 2\nepisodes: 2\n"
                "max_steps: 50\nseeds: [1, 2]\nparameters:\n"
                "  lr: {log_uniform: [0.0001, 0.01]}\n  lr_schedule: {choice: [constant, linear]}\n"
                "  scale_inputs: {choice: [true, false]}\n  gamma: {uniform: [0.98, 0.999]}\n"
                "  hidden: {choice: [[24, 48], [64, 64]]}\n  batch_size: {choice: [64, 128]}\n"
                "  target_update: {choice: [0, 200]}\n  double_dqn: {choice: [true, false]}\n"
                "  loss: {choice: [mse, huber]}\n  epsilon: {uniform: [0.3, 1.0]}\n"
                "  epsilon_decay: {log_uniform: [0.002, 0.05]}\n"
                "  epsilon_min: {choice: [0.0, 0.01]}\n")
    subprocess.run([MCSWEEP, "run", wide, "--db", wide_db, "--threads", "2"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    dash, url = start_dashboard(wide_db, "127.0.0.1:0")
    try:
        driver.get(url + "?sweep=1")
        widths = wait_for("the wide sweep's jobs", lambda: driver.js(
            "const rows = document.querySelectorAll('#jobs tbody tr').length;"
            "return rows === 8 ? [document.documentElement.scrollWidth,"
            " document.documentElement.clientWidth, document.getElementById('jobs').scrollWidth]"
            " : null;"))
        assert widths[2] > widths[1], ("the table should be wider than the window", widths)
        assert widths[0] <= widths[1], ("the page scrolls sideways", widths)
        # The search's chart counts configurations: its ticks are whole numbers.
        ticks = wait_for("the search's chart", lambda: driver.js(
            "const h = window.mcsweep.history(); return h && h.axes[0]._values ?"
            " h.axes[0]._values.map(String) : null;"))
        assert all(t == "" or t.replace(",", "").isdigit() for t in ticks) and any(ticks), ticks
        # No tick label of the score-against-parameter charts is cut at its chart's edge.
        cut = driver.js(
            "const out = [];"
            "for (const s of document.querySelectorAll('#scatters svg')) {"
            "  const w = Number(s.getAttribute('width'));"
            "  for (const t of s.querySelectorAll('text')) { const b = t.getBBox();"
            "    if (b.x < 0 || b.x + b.width > w) out.push(t.textContent); } }"
            "return out;")
        assert cut == [], cut
        # Two seeds a configuration, one a legend entry says so in words that agree.
        labels = driver.js("return window.mcsweep.plot().series.map(s => s.label)")
        assert any(l.endswith("(2 seeds)") for l in labels if l), labels
    finally:
        dash.terminate()
        dash.wait(timeout=10)


def scale_check(driver, tmp):
    """A sweep of 1,000 jobs x 1,000 episodes: how long the page takes to open (measured, not
    asserted beyond a bound that only a broken page misses)."""
    spec = os.path.join(tmp, "big.yaml")
    db = os.path.join(tmp, "big.db")
    text = ("name: big\nalgorithm: qlearning\nmethod: random\ncount: 1000\nseed: 1\n"
            "episodes: 1000\nmax_steps: 20\nseeds: [1]\nparameters:\n"
            "  alpha: {uniform: [0.05, 0.9]}\n  gamma: {uniform: [0.9, 1.0]}\n")
    with open(spec, "w") as f:
        f.write(text)
    subprocess.run([MCSWEEP, "run", spec, "--db", db, "--threads", "2"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    dash, url = start_dashboard(db, "127.0.0.1:0")
    try:
        driver.get(url + "?sweep=1")
        # The page's own marks, in ms from the navigation's start (performance.now() counts
        # from it): data loaded, chart drawn, jobs table drawn, search and parameters drawn.
        timings = wait_for("the big sweep drawn", lambda: (lambda t: t if "search" in t else None)(
            driver.js("return window.mcsweep.timings")), seconds=60)
        assert driver.js("return document.querySelectorAll('#jobs tbody tr').length") == 1000
        assert driver.js("return window.mcsweep.plot().series.length") > 10
        print("dashboard browser test: opening 1,000 x 1,000, ms since navigation:",
              json.dumps(timings))
        # While a second sweep of the same size runs into the same database, open and
        # updating: the longest the page's thread was held up (what a click would wait).
        live_spec = text.replace("name: big", "name: big-live").replace("max_steps: 20",
                                                                          "max_steps: 200")
        with open(os.path.join(tmp, "live.yaml"), "w") as f:
            f.write(live_spec)
        live = subprocess.Popen([MCSWEEP, "run", os.path.join(tmp, "live.yaml"), "--db", db,
                                 "--threads", "1"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            driver.get(url + "?sweep=2")
            assert live.poll() is None, live.stderr.read()
            wait_for("the live sweep drawn", lambda: driver.js(
                "return window.mcsweep.plot() && "
                "document.querySelectorAll('#jobs tbody tr').length === 1000"), seconds=60)
            driver.js("window.mcsweep.responsiveness.reset()")
            before = driver.js("return [window.mcsweep.stored(), window.mcsweep.refreshes()]")
            # Five refreshes of the open page while the sweep runs (about 5 s).
            wait_for("five refreshes", lambda: driver.js(
                "return window.mcsweep.refreshes()") >= before[1] + 5, seconds=60)
            worst = driver.js("return window.mcsweep.responsiveness.worst")
            grew = driver.js("return window.mcsweep.stored()") > before[0] or live.poll() is not None
        finally:
            live.terminate()
            live.wait(timeout=30)
        assert grew, "the live sweep's chart did not update"
        print("dashboard browser test: a live sweep of 1,000 jobs x 1,000 episodes, 5 refreshes open: "
              "the page's thread held up at most %.0f ms" % worst)
        return timings["search"] / 1000.0
    finally:
        dash.terminate()
        dash.wait(timeout=10)


def paged_check(driver, tmp, copies=1000):
    """A sweep of 200,000 jobs: a real sweep of 200 one-episode jobs, its rows copied 1,000 times
    over in the database as the coordinator stores them (ended jobs with their figures kept).
    The page's first look (the counts and a page of its table) comes before the chart's reply,
    no reply carries more than a page of the table or the chart's jobs, and the table turns
    pages and sorts on the server."""
    db = run_into(tmp, "paged",
                  "name: paged\nalgorithm: qlearning\nepisodes: 1\nmax_steps: 20\nmodels: none\n"
                  "parameters:\n  alpha: [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5,"
                  " 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0]\n"
                  "  gamma: [0.5, 0.6, 0.7, 0.8, 0.9, 0.91, 0.93, 0.95, 0.97, 0.99]\n")
    conn = sqlite3.connect(db)
    n = conn.execute("SELECT COUNT(*) FROM jobs").fetchone()[0]
    assert n == 200, n
    columns = [r[1] for r in conn.execute("PRAGMA table_info(jobs)")]
    copied = ", ".join("id + k.n * 200" if c == "id" else "idx + k.n * 200" if c == "idx" else
                       "seed + k.n * 1000003" if c == "seed" else c for c in columns)
    ep_columns = ", ".join("job_id + k.n * 200" if r[1] == "job_id" else r[1]
                           for r in conn.execute("PRAGMA table_info(episode_blocks)"))
    copies_cte = "WITH RECURSIVE k(n) AS (SELECT 1 UNION ALL SELECT n + 1 FROM k WHERE n < %d) " % (
        copies - 1)
    conn.executescript(
        "BEGIN;"
        + copies_cte + "INSERT INTO jobs (%s) SELECT %s FROM (SELECT * FROM jobs WHERE id <= 200), k;"
        % (", ".join(columns), copied)
        + copies_cte + "INSERT INTO episode_blocks SELECT %s FROM (SELECT * FROM episode_blocks WHERE job_id <= 200), k;"
        % ep_columns
        + "UPDATE sweeps SET jobs = %d;" % (200 * copies)
        + "DELETE FROM job_counts; INSERT INTO job_counts (sweep_id, status, jobs, episodes, started,"
          " unrun) SELECT j.sweep_id, j.status, COUNT(*), SUM(j.episodes), SUM(j.episodes > 0),"
          " SUM(MAX(0, s.episodes_per_job - j.episodes)) FROM jobs j JOIN sweeps s ON"
          " s.id = j.sweep_id GROUP BY j.sweep_id, j.status;"
        "COMMIT;")
    conn.close()
    total = 200 * copies
    dash, url = start_dashboard(db, "127.0.0.1:0")
    try:
        driver.get(url + "?sweep=1")
        timings = wait_for("the large sweep drawn", lambda: (lambda t: t if "search" in t else None)(
            driver.js("return window.mcsweep.timings")), seconds=120)
        assert timings["first_paint"] < timings["loaded"], timings
        rows = driver.js("return window.mcsweep.pageRows")
        assert rows == {"total": total, "rows": 100}, rows
        assert driver.js("return document.querySelectorAll('#jobs tbody tr').length") == 100
        assert driver.js("return document.getElementById('page-rows').textContent") == (
            "rows 1-100 of %s" % format(total, ","))
        # What the page was sent: the largest reply and all of them, in bytes.
        sizes = driver.js("return performance.getEntriesByType('resource')"
                          ".filter(r => r.name.includes('/api/')).map(r => r.decodedBodySize)")
        assert max(sizes) < 4_000_000 and sum(sizes) < 12_000_000, sizes
        series = driver.js("return window.mcsweep.plot().series.map(s => s.label)")
        assert len(series) > 10, series
        # The next page, then sorted by the reward on the server: best first.
        driver.js("document.getElementById('next').click()")
        wait_for("the second page", lambda: driver.js(
            "return document.getElementById('page-rows').textContent") == (
                "rows 101-200 of %s" % format(total, ",")))
        driver.js("for (const th of document.querySelectorAll('#jobs thead th'))"
                  "  if (th.textContent.startsWith('final_ma100')) th.click();")
        driver.js("for (const th of document.querySelectorAll('#jobs thead th'))"
                  "  if (th.textContent.startsWith('final_ma100')) th.click();")
        with sqlite3.connect(db) as check:
            best = check.execute("SELECT MAX(last100_mean) FROM jobs").fetchone()[0]
        column = driver.js("const ths = [...document.querySelectorAll('#jobs thead th')];"
                           "return ths.findIndex(th => th.textContent.startsWith('final_ma100'));")
        top = ("const r = document.querySelector('#jobs tbody tr');"
               "return r ? r.cells[%d].textContent : '';" % column)
        wait_for("sorted by final_ma100, best first", lambda: driver.js(top) and abs(
            float(driver.js(top)) - best) < 0.01 and driver.js(
                "return document.getElementById('page-rows').textContent").startswith("rows 1-"),
            seconds=60)
        print("dashboard browser test: a sweep of %s jobs, ms since navigation: %s" % (
            format(total, ","), json.dumps(timings)))
    finally:
        dash.terminate()
        dash.wait(timeout=10)


def netns_check(db, tmp):
    ns = "mcsweep-dash-%d" % os.getpid()
    try:
        made = os.geteuid() == 0 and subprocess.run(["ip", "netns", "add", ns]).returncode == 0
    except FileNotFoundError:
        made = False
    if not made:
        print("dashboard browser test: no network namespace here, token check skipped")
        return
    dash = None
    try:
        # An address that is not 127.x, reachable only inside the namespace.
        for cmd in (["ip", "-n", ns, "link", "set", "lo", "up"],
                    ["ip", "-n", ns, "addr", "add", "10.77.0.1/32", "dev", "lo"]):
            subprocess.run(cmd, check=True)
        token = os.path.join(tmp, "token")
        with open(token, "w") as f:
            f.write("browser-test-token-0123456789\n")
        refused = subprocess.run(["ip", "netns", "exec", ns, MCSWEEP, "dashboard", "--db", db,
                                  "--listen", "10.77.0.1:0"], capture_output=True, text=True,
                                 timeout=30)
        assert refused.returncode == 2 and "--token-file" in refused.stderr, refused.stderr
        dash, url = start_dashboard(db, "10.77.0.1:0", ["--token-file", token], netns=ns)

        def dom(address):
            return subprocess.run(
                ["ip", "netns", "exec", ns, "chromium", "--headless", "--no-sandbox",
                 "--disable-gpu", "--virtual-time-budget=3000", "--dump-dom", address],
                capture_output=True, text=True, timeout=60).stdout
        without = dom(url)
        assert "unauthorized" in without and "Sweeps" not in without, without[:300]
        with_token = dom(url + "?token=browser-test-token-0123456789&sweep=1")
        assert "<h2>Sweeps</h2>" in with_token and "unauthorized" not in with_token, with_token[:300]
    finally:
        if dash:
            dash.terminate()
            dash.wait(timeout=10)
        subprocess.run(["ip", "netns", "del", ns])


if __name__ == "__main__":
    main()
