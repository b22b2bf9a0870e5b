// One episode of a stored agent and its maps, drawn on canvases: the hill, the car and the flag
// at their real positions (the hill is Gymnasium's, height sin(3x) over x in [-1.2, 0.6]), play,
// pause and scrub, the action and the cumulative reward at each step; the policy map (the action
// over position x velocity, the episode's path drawn on it) and the value map with its colour
// scale. Used by `mcsweep play --format html` and the dashboard's job page; it fetches nothing.
//
// mcsweepAgentView(root, data) fills `root` and returns {seek(step), step(), playing(), play(),
// pause()}. `data`: {title, environment, discrete, goal, positions[], velocities[], actions[]
// (null first), rewards[], map: {columns, rows, actions[], values[], learnt[]}, value_label}.
// Every string goes on the page as text. Each map has its axes (position across, velocity up,
// ticked); a cell training never updated (learnt 0: a Q-table's bin never visited) is drawn
// white, in neither the policy's colours nor the value scale.
// The hill's and the maps' extent: position in [-1.2, 0.6], speed at most 0.07.
const AGENT_VIEW_MIN_X = -1.2, AGENT_VIEW_MAX_X = 0.6, AGENT_VIEW_MAX_V = 0.07;

// An element of `tag` with `attrs`, appended to `parent`; and one holding `s` as its text.
function agentViewElement(tag, attrs, parent) {
  'use strict';
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}
function agentViewText(tag, s, parent, attrs) {
  'use strict';
  const e = agentViewElement(tag, attrs, parent);
  e.textContent = s;
  return e;
}

// The view's style, once a page, wherever it is shown.
function agentViewStyle() {
  'use strict';
  if (document.getElementById('mcsweep-agent-style')) return;
  agentViewText(
      'style',
      [
        '.agent-view canvas { border: 1px solid #ccc; display: block; }',
        '.agent-view .controls { margin: 8px 0 16px; display: flex; gap: 12px; align-items: center; }',
        '.agent-view .scrub { width: 360px; }',
        '.agent-view .readout { font-family: ui-monospace, monospace; white-space: pre; }',
        '.agent-view .maps { display: flex; gap: 24px; }',
        '.agent-view figure { margin: 0; }',
        '.agent-view figcaption { font-size: 12px; color: #555; margin-top: 4px; }',
        '.agent-view canvas.scale { border: none; }',
        '.agent-view .map-frame { display: grid; grid-template-columns: 52px auto; }',
        '.agent-view .axis { position: relative; font-size: 11px; color: #333; }',
        '.agent-view .axis span { position: absolute; white-space: nowrap; }',
        '.agent-view .axis.y span { right: 4px; transform: translateY(-50%); }',
        '.agent-view .axis.x { height: 16px; }',
        '.agent-view .axis.x span { top: 2px; transform: translateX(-50%); }',
        '.agent-view .axis-title { font-size: 11px; color: #555; text-align: center; }',
        '.agent-view .axis-title.y { grid-column: 1 / 3; text-align: left; }',
      ].join('\n'),
      document.head, {id: 'mcsweep-agent-style'});
}

// The ticks of the maps' axes: position across, velocity up.
const AGENT_VIEW_POSITION_TICKS = [-1.2, -0.9, -0.6, -0.3, 0, 0.3, 0.6];
const AGENT_VIEW_VELOCITY_TICKS = [-0.07, -0.035, 0, 0.035, 0.07];

// A map's canvas in `parent` with its axes: the velocity's ticks left of it, the position's under
// it, each axis titled.
function agentViewMapFrame(parent, cls) {
  'use strict';
  const el = agentViewElement, text = agentViewText;
  const frame = el('div', {class: 'map-frame'}, parent);
  text('div', 'velocity \u2191', frame, {class: 'axis-title y'});
  const y = el('div', {class: 'axis y'}, frame);
  const canvas = el('canvas', {width: 320, height: 240, class: cls}, frame);
  for (const v of AGENT_VIEW_VELOCITY_TICKS) {
    const t = (v + AGENT_VIEW_MAX_V) / (2 * AGENT_VIEW_MAX_V);
    text('span', String(v), y, {style: 'top: ' + ((1 - t) * 240) + 'px'});
  }
  el('div', {}, frame);
  const x = el('div', {class: 'axis x'}, frame);
  for (const p of AGENT_VIEW_POSITION_TICKS) {
    const t = (p - AGENT_VIEW_MIN_X) / (AGENT_VIEW_MAX_X - AGENT_VIEW_MIN_X);
    text('span', String(p), x, {style: 'left: ' + (t * 320) + 'px'});
  }
  el('div', {}, frame);
  text('div', 'position \u2192', frame, {class: 'axis-title'});
  return canvas;
}

// The view's parts in `root`: the title, the scene, the controls, the two maps and the scale.
function agentViewLayout(root, data, n) {
  'use strict';
  const el = agentViewElement, text = agentViewText;
  root.classList.add('agent-view');
  text('h2', data.title, root);
  const scene = el('canvas', {width: 640, height: 300, class: 'scene'}, root);
  const controls = el('div', {class: 'controls'}, root);
  const button = text('button', 'play', controls, {type: 'button', class: 'play'});
  const slider =
      el('input', {type: 'range', min: 0, max: n - 1, value: 0, class: 'scrub'}, controls);
  const readout = text('span', '', controls, {class: 'readout'});
  const maps = el('div', {class: 'maps'}, root);
  const unlearnt = (data.map.learnt || []).some(l => !l) ?
      '; white: states training never reached (their values are the table\'s zeros)' : '';
  const policyBox = el('figure', {}, maps);
  const policy = agentViewMapFrame(policyBox, 'policy');
  text(
      'figcaption',
      (data.discrete ? 'policy: push left (blue), none (grey), right (red)' :
                       'policy: force from -1 (blue) to 1 (red)') + unlearnt,
      policyBox);
  const valueBox = el('figure', {}, maps);
  const value = agentViewMapFrame(valueBox, 'value');
  const scale = el('canvas', {width: 320, height: 28, class: 'scale'}, valueBox);
  text('figcaption', 'value: ' + data.value_label + unlearnt, valueBox);
  return {scene, button, slider, readout, policy, value, scale};
}

// The hill, the flag at `goal` and the car at `x`, along the slope.
function agentViewDrawScene(scene, goal, x) {
  'use strict';
  const MIN_X = AGENT_VIEW_MIN_X, MAX_X = AGENT_VIEW_MAX_X;
  const hill = x => Math.sin(3 * x);
  const sx = x => 20 + (x - MIN_X) / (MAX_X - MIN_X) * (scene.width - 40);
  const sy = y => scene.height - 30 - (y + 1) / 2 * (scene.height - 80);
  const g = scene.getContext('2d');
  g.clearRect(0, 0, scene.width, scene.height);
  g.strokeStyle = '#333';
  g.lineWidth = 2;
  g.beginPath();
  for (let i = 0; i <= 200; ++i) {
    const x = MIN_X + (MAX_X - MIN_X) * i / 200;
    i ? g.lineTo(sx(x), sy(hill(x))) : g.moveTo(sx(x), sy(hill(x)));
  }
  g.stroke();
  const fx = sx(goal), fy = sy(hill(goal));  // the flag
  g.beginPath();
  g.moveTo(fx, fy);
  g.lineTo(fx, fy - 40);
  g.stroke();
  g.fillStyle = '#d4a017';
  g.beginPath();
  g.moveTo(fx, fy - 40);
  g.lineTo(fx + 22, fy - 33);
  g.lineTo(fx, fy - 26);
  g.fill();
  const angle = Math.atan2(sy(hill(x + 0.01)) - sy(hill(x)), sx(x + 0.01) - sx(x));
  g.save();
  g.translate(sx(x), sy(hill(x)));
  g.rotate(angle);
  g.fillStyle = '#1f5fa8';
  g.fillRect(-18, -16, 36, 12);
  g.fillStyle = '#222';
  for (const wx of [-11, 11]) {
    g.beginPath();
    g.arc(wx, -4, 4, 0, 2 * Math.PI);
    g.fill();
  }
  g.restore();
}

// An action's colour: the discrete car's left, none, right; the continuous car's force from -1
// (blue) to 1 (red).
function agentViewActionColour(discrete, a) {
  'use strict';
  if (discrete) return ['#3b6fd1', '#bbbbbb', '#d13b3b'][a] || '#000';
  const t = Math.max(-1, Math.min(1, a));
  const r = t > 0 ? 255 : Math.round(255 * (1 + t)), b = t < 0 ? 255 : Math.round(255 * (1 - t));
  return 'rgb(' + r + ',' + Math.round(255 * (1 - Math.abs(t))) + ',' + b + ')';
}

// A value's colour between `lo` and `hi`: dark blue (low) to yellow (high).
function agentViewValueColour(v, lo, hi) {
  'use strict';
  const t = hi > lo ? (v - lo) / (hi - lo) : 0.5;
  const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  const f = t * (stops.length - 1), i = Math.min(stops.length - 2, Math.floor(f)), u = f - i;
  const c = stops[i].map((s, j) => Math.round(s + (stops[i + 1][j] - s) * u));
  return 'rgb(' + c.join(',') + ')';
}

// The map's cells painted on canvas `c` (position across, velocity up); the image, to draw the
// path over again at every step.
function agentViewPaintMap(c, map, colour, cells) {
  'use strict';
  const g = c.getContext('2d');
  const w = c.width / map.columns, h = c.height / map.rows;
  for (let r = 0; r < map.rows; ++r) {
    for (let col = 0; col < map.columns; ++col) {
      g.fillStyle = colour(cells[r * map.columns + col], r * map.columns + col);
      g.fillRect(col * w, c.height - (r + 1) * h, Math.ceil(w), Math.ceil(h));
    }
  }
  return g.getImageData(0, 0, c.width, c.height);
}

// The labels of a scale from `lo` to `hi` (its ends and middle), all with the same decimals: as
// many as show the range's third significant digit (-10.0, -5.0, 0.0; 0.120, 0.135, 0.150).
function agentViewScaleLabels(lo, hi) {
  'use strict';
  const span = Math.abs(hi - lo) || Math.abs(hi) || 1;
  const decimals = Math.max(0, Math.min(6, 2 - Math.floor(Math.log10(span))));
  return [lo, (lo + hi) / 2, hi].map(v => (Math.abs(v) < 0.5 * 10 ** -decimals ? 0 : v).toFixed(decimals));
}

// The value map's colour scale from `lo` to `hi`, its ends and middle written under it.
function agentViewDrawScale(scale, lo, hi) {
  'use strict';
  const g = scale.getContext('2d');
  for (let i = 0; i < scale.width; ++i) {
    g.fillStyle = agentViewValueColour(lo + (hi - lo) * i / (scale.width - 1), lo, hi);
    g.fillRect(i, 0, 1, 12);
  }
  g.fillStyle = '#222';
  g.font = '11px sans-serif';
  const [left, middle, right] = agentViewScaleLabels(lo, hi);
  g.fillText(left, 0, 26);
  g.fillText(middle, (scale.width - g.measureText(middle).width) / 2, 26);
  g.fillText(right, scale.width - g.measureText(right).width, 26);
  scale.dataset.labels = [left, middle, right].join(' ');
}

// The episode's path over map `image` on canvas `c`, step `k` marked.
function agentViewDrawPath(c, image, data, k) {
  'use strict';
  const MIN_X = AGENT_VIEW_MIN_X, MAX_X = AGENT_VIEW_MAX_X, MAX_V = AGENT_VIEW_MAX_V;
  const mx = x => (x - MIN_X) / (MAX_X - MIN_X) * c.width;
  const my = v => c.height - (v + MAX_V) / (2 * MAX_V) * c.height;
  const g = c.getContext('2d');
  g.putImageData(image, 0, 0);
  g.strokeStyle = '#000';
  g.lineWidth = 1.5;
  g.beginPath();
  for (let i = 0; i < data.positions.length; ++i) {
    const x = mx(data.positions[i]), y = my(data.velocities[i]);
    i ? g.lineTo(x, y) : g.moveTo(x, y);
  }
  g.stroke();
  g.fillStyle = '#fff';
  g.beginPath();
  g.arc(mx(data.positions[k]), my(data.velocities[k]), 4, 0, 2 * Math.PI);
  g.fill();
  g.stroke();
}

function mcsweepAgentView(root, data) {
  'use strict';
  agentViewStyle();
  const n = data.positions.length;
  const cumulative = [];
  data.rewards.reduce((sum, r, i) => (cumulative[i] = sum + r), 0);
  const {scene, button, slider, readout, policy, value, scale} = agentViewLayout(root, data, n);
  const values = data.map.values;
  const learnt = data.map.learnt || values.map(() => 1);
  // The scale spans the learnt cells' values alone; a cell never updated is white on both maps.
  const seen = values.filter((v, i) => learnt[i]);
  const lo = seen.length ? Math.min(...seen) : 0, hi = seen.length ? Math.max(...seen) : 0;
  const cell = (i, colour) => learnt[i] ? colour : '#ffffff';
  const policyImage = agentViewPaintMap(policy, data.map, (a, i) => cell(i, agentViewActionColour(data.discrete, a)),
                                        data.map.actions);
  const valueImage =
      agentViewPaintMap(value, data.map, (v, i) => cell(i, agentViewValueColour(v, lo, hi)), values);
  agentViewDrawScale(scale, lo, hi);

  let current = 0, timer = null;
  function seek(k) {
    current = Math.max(0, Math.min(n - 1, k | 0));
    slider.value = current;
    agentViewDrawScene(scene, data.goal, data.positions[current]);
    agentViewDrawPath(policy, policyImage, data, current);
    agentViewDrawPath(value, valueImage, data, current);
    const a = data.actions[current];
    readout.textContent = 'step ' + current + ' of ' + (n - 1) + '   action ' +
        (a === null        ? '-' :
             data.discrete ? ['left', 'none', 'right'][a] :
                             a.toFixed(3)) +
        '   reward ' + cumulative[current].toFixed(2) + '   position ' +
        data.positions[current].toFixed(4) + '   velocity ' + data.velocities[current].toFixed(5);
  }
  function pause() {
    clearInterval(timer);
    timer = null;
    button.textContent = 'play';
  }
  function play() {
    if (current >= n - 1) seek(0);
    button.textContent = 'pause';
    timer = setInterval(() => (current >= n - 1 ? pause() : seek(current + 1)), 30);
  }
  button.addEventListener('click', () => (timer ? pause() : play()));
  slider.addEventListener('input', () => {
    pause();
    seek(Number(slider.value));
  });
  seek(0);
  return {seek, step: () => current, playing: () => timer !== null, play, pause};
}
