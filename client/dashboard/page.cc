#include "client/dashboard/page.h"

namespace mcsweep {

std::string_view DashboardPage() {
  static constexpr std::string_view kPage = R"html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>mcsweep dashboard</title>
<style>
body { font: 14px system-ui, sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
th, td { padding: 2px 10px; text-align: right; border-bottom: 1px solid #eee; }
th { cursor: pointer; background: #f6f6f6; }
td.l, th.l { text-align: left; }
tr.sweep { cursor: pointer; }
tr.sweep:hover { background: #f0f6ff; }
.bar { display: inline-block; width: 120px; height: 8px; background: #eee; vertical-align: middle; }
.bar > span { display: block; height: 8px; background: #4477aa; }
#error { color: #b00; }
</style>
</head>
<body>
<h1>mcsweep</h1>
<p id="error"></p>
<h2>Sweeps</h2>
<table id="sweeps"><thead><tr><th>id</th><th class="l">name</th><th class="l">algorithm</th>
<th>progress</th><th>queued</th><th>running</th><th>paused</th><th>done</th><th>stopped</th>
<th>failed</th><th>episodes</th></tr></thead><tbody></tbody></table>
<div id="sweep" hidden>
<h2 id="sweep-title"></h2>
<p><label>filter <input id="filter" placeholder="key=value"></label></p>
<table id="jobs"><thead></thead><tbody></tbody></table>
</div>
<script>
"use strict";
const token = new URLSearchParams(location.search).get("token");
async function api(path) {
  const headers = token ? {"Authorization": "Bearer " + token} : {};
  const r = await fetch(path, {headers});
  if (!r.ok) throw new Error(path + ": HTTP " + r.status);
  return r.json();
}
function cell(tr, text, left) {
  const td = document.createElement("td");
  td.textContent = text === null || text === undefined ? "" : String(text);
  if (left) td.className = "l";
  tr.appendChild(td);
  return td;
}
function num(v, digits) { return v === null || v === undefined ? "" : v.toFixed(digits); }
let selected = null, sortKey = "id", sortDir = 1;
async function refreshSweeps() {
  const data = await api("/api/sweeps");
  const body = document.querySelector("#sweeps tbody");
  body.replaceChildren();
  for (const s of data.sweeps) {
    const tr = document.createElement("tr");
    tr.className = "sweep";
    tr.dataset.id = s.id;
    cell(tr, s.id);
    cell(tr, s.name, true);
    cell(tr, s.algorithm, true);
    const bar = document.createElement("span");
    bar.className = "bar";
    const fill = document.createElement("span");
    fill.style.width = (s.episodes_total ? 100 * s.episodes_stored / s.episodes_total : 0) + "%";
    bar.appendChild(fill);
    cell(tr, "").appendChild(bar);
    for (const k of ["queued", "running", "paused", "done", "stopped", "failed"]) cell(tr, s[k]);
    cell(tr, s.episodes_stored + " / " + s.episodes_total);
    tr.addEventListener("click", () => { selected = s.id; refreshSweep(); });
    body.appendChild(tr);
  }
}
async function refreshSweep() {
  if (selected === null) return;
  const data = await api("/api/sweeps/" + selected);
  document.getElementById("sweep").hidden = false;
  document.getElementById("sweep-title").textContent = "Sweep " + data.sweep.id + ": " + data.sweep.name;
  const cols = ["id", ...data.swept, "seed", "status", "episodes", "final_moving_average", "last_eval"];
  const head = document.querySelector("#jobs thead");
  head.replaceChildren();
  const htr = document.createElement("tr");
  for (const c of cols) {
    const th = document.createElement("th");
    th.textContent = c;
    th.addEventListener("click", () => { sortDir = sortKey === c ? -sortDir : 1; sortKey = c; refreshSweep(); });
    htr.appendChild(th);
  }
  head.appendChild(htr);
  const value = (j, c) => c in j ? j[c] : (j.params ? j.params[c] : null);
  const filter = document.getElementById("filter").value.split("=");
  let jobs = data.jobs;
  if (filter.length === 2 && filter[0]) {
    jobs = jobs.filter(j => String(value(j, filter[0].trim())) === filter[1].trim());
  }
  jobs.sort((a, b) => {
    const x = value(a, sortKey), y = value(b, sortKey);
    if (x === y) return 0;
    if (x === null) return 1;
    if (y === null) return -1;
    return (x < y ? -1 : 1) * sortDir;
  });
  const body = document.querySelector("#jobs tbody");
  body.replaceChildren();
  for (const j of jobs) {
    const tr = document.createElement("tr");
    for (const c of cols) {
      const v = value(j, c);
      cell(tr, typeof v === "number" && !Number.isInteger(v) ? num(v, 2) :
               (typeof v === "object" && v !== null ? JSON.stringify(v) : v), typeof v === "string");
    }
    body.appendChild(tr);
  }
}
document.getElementById("filter").addEventListener("input", () => refreshSweep());
async function tick() {
  try {
    await refreshSweeps();
    await refreshSweep();
    document.getElementById("error").textContent = "";
  } catch (e) {
    document.getElementById("error").textContent = String(e);
  }
}
tick();
setInterval(tick, 1000);
</script>
</body>
</html>
)html";
  return kPage;
}

}  // namespace mcsweep
