// One episode of a stored agent and its maps, drawn on canvases: the hill, the car and the flag
// at their real positions (the hill is Gymnasium's, height sin(3x) over x in [-1.2, 0.6]), play,
// pause and scrub, the action and the cumulative reward at each step; the policy map (the action
// over position x velocity, the episode's path drawn on it) and the value map with its colour
// scale. Used by `mcsweep play --format html` and the dashboard's job page; it fetches nothing.
//
// mcsweepAgentView(root, data) fills `root` and returns {seek(step), step(), playing(), play(),
// pause()}. `data`: {title, environment, discrete, goal, positions[], velocities[], actions[]
// (null first), rewards[], map: {columns, rows, actions[], values[]}, value_label}. Every string
// goes on the page as text.
function mcsweepAgentView(root, data) {
  'use strict';
  const MIN_X = -1.2, MAX_X = 0.6, MAX_V = 0.07;
  const el = (tag, attrs, parent) => {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  };
  const text = (tag, s, parent, attrs) => {
    const e = el(tag, attrs, parent);
    e.textContent = s;
    return e;
  };
  if (!document.getElementById('mcsweep-agent-style')) {  // once a page, wherever it is shown
    text(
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
        ].join('\n'),
        document.head, {id: 'mcsweep-agent-style'});
  }
  root.classList.add('agent-view');
  const n = data.positions.length;
  const cumulative = [];
  data.rewards.reduce((sum, r, i) => (cumulative[i] = sum + r), 0);

  text('h2', data.title, root);
  const scene = el('canvas', {width: 640, height: 300, class: 'scene'}, root);
  const controls = el('div', {class: 'controls'}, root);
  const button = text('button', 'play', controls, {type: 'button', class: 'play'});
  const slider =
      el('input', {type: 'range', min: 0, max: n - 1, value: 0, class: 'scrub'}, controls);
  const readout = text('span', '', controls, {class: 'readout'});
  const maps = el('div', {class: 'maps'}, root);
  const policyBox = el('figure', {}, maps);
  const policy = el('canvas', {width: 320, height: 240, class: 'policy'}, policyBox);
  text(
      'figcaption',
      data.discrete ? 'policy: push left (blue), none (grey), right (red)' :
                      'policy: force from -1 (blue) to 1 (red)',
      policyBox);
  const valueBox = el('figure', {}, maps);
  const value = el('canvas', {width: 320, height: 240, class: 'value'}, valueBox);
  const scale = el('canvas', {width: 320, height: 28, class: 'scale'}, valueBox);
  text('figcaption', 'value: ' + data.value_label, valueBox);

  const hill = x => Math.sin(3 * x);
  const sx = x => 20 + (x - MIN_X) / (MAX_X - MIN_X) * (scene.width - 40);
  const sy = y => scene.height - 30 - (y + 1) / 2 * (scene.height - 80);

  function drawScene(k) {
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
    const fx = sx(data.goal), fy = sy(hill(data.goal));  // the flag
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
    const x = data.positions[k];  // the car, along the slope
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

  // Map canvases: position across, velocity up.
  const mx = (c, x) => (x - MIN_X) / (MAX_X - MIN_X) * c.width;
  const my = (c, v) => c.height - (v + MAX_V) / (2 * MAX_V) * c.height;
  function colourOfAction(a) {
    if (data.discrete) return ['#3b6fd1', '#bbbbbb', '#d13b3b'][a] || '#000';
    const t = Math.max(-1, Math.min(1, a));
    const r = t > 0 ? 255 : Math.round(255 * (1 + t)), b = t < 0 ? 255 : Math.round(255 * (1 - t));
    return 'rgb(' + r + ',' + Math.round(255 * (1 - Math.abs(t))) + ',' + b + ')';
  }
  const values = data.map.values;
  const lo = Math.min(...values), hi = Math.max(...values);
  function colourOfValue(v) {  // dark blue (low) to yellow (high)
    const t = hi > lo ? (v - lo) / (hi - lo) : 0.5;
    const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
    const f = t * (stops.length - 1), i = Math.min(stops.length - 2, Math.floor(f)), u = f - i;
    const c = stops[i].map((s, j) => Math.round(s + (stops[i + 1][j] - s) * u));
    return 'rgb(' + c.join(',') + ')';
  }
  function paintMap(c, colour, cells) {
    const g = c.getContext('2d');
    const w = c.width / data.map.columns, h = c.height / data.map.rows;
    for (let r = 0; r < data.map.rows; ++r) {
      for (let col = 0; col < data.map.columns; ++col) {
        g.fillStyle = colour(cells[r * data.map.columns + col]);
        g.fillRect(col * w, c.height - (r + 1) * h, Math.ceil(w), Math.ceil(h));
      }
    }
    const image = g.getImageData(0, 0, c.width, c.height);
    return image;
  }
  const policyImage = paintMap(policy, colourOfAction, data.map.actions);
  const valueImage = paintMap(value, colourOfValue, values);
  (function drawScale() {
    const g = scale.getContext('2d');
    for (let i = 0; i < scale.width; ++i) {
      g.fillStyle = colourOfValue(lo + (hi - lo) * i / (scale.width - 1));
      g.fillRect(i, 0, 1, 12);
    }
    g.fillStyle = '#222';
    g.font = '11px sans-serif';
    g.fillText(lo.toPrecision(4), 0, 26);
    const label = hi.toPrecision(4);
    g.fillText(label, scale.width - g.measureText(label).width, 26);
  })();
  function drawPath(c, image, k) {
    const g = c.getContext('2d');
    g.putImageData(image, 0, 0);
    g.strokeStyle = '#000';
    g.lineWidth = 1.5;
    g.beginPath();
    for (let i = 0; i < n; ++i) {
      const x = mx(c, data.positions[i]), y = my(c, data.velocities[i]);
      i ? g.lineTo(x, y) : g.moveTo(x, y);
    }
    g.stroke();
    g.fillStyle = '#fff';
    g.beginPath();
    g.arc(mx(c, data.positions[k]), my(c, data.velocities[k]), 4, 0, 2 * Math.PI);
    g.fill();
    g.stroke();
  }

  let current = 0, timer = null;
  function seek(k) {
    current = Math.max(0, Math.min(n - 1, k | 0));
    slider.value = current;
    drawScene(current);
    drawPath(policy, policyImage, current);
    drawPath(value, valueImage, current);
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
