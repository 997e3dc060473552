// The viewer page's fixed text (viewer_page_template.h): HTML, CSS and JavaScript as raw strings.
#include "viewer_page_template.h"

namespace rgbdvio::viewer_detail {

const char* const kPageHead = R"page(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>)page";

const char* const kPageStyle = R"page(</title>
<style>
  html, body { margin: 0; height: 100%; overflow: hidden; background: #16181d; color: #e6e6e6;
               font: 13px/1.35 system-ui, sans-serif; }
  #view { position: absolute; inset: 0; }
  .panel { position: absolute; background: rgba(22, 24, 29, 0.86); border: 1px solid #2e323b;
           border-radius: 6px; padding: 8px 10px; }
  #summary { top: 10px; left: 10px; max-width: 46%; }
  #summary h1 { font-size: 15px; margin: 0 0 6px 0; }
  table { border-collapse: collapse; }
  td, th { padding: 1px 6px; text-align: right; white-space: nowrap; }
  td:first-child, th:first-child { text-align: left; }
  th { font-weight: 600; color: #aab; }
  #layers label { margin-right: 10px; white-space: nowrap; }
  #colourbar { display: inline-block; width: 140px; height: 10px; vertical-align: middle; margin: 0 6px;
               border: 1px solid #444; }
  .swatch { display: inline-block; width: 12px; height: 4px; vertical-align: middle; margin-right: 4px; }
  #timeline { left: 10px; right: 10px; bottom: 10px; }
  #slider { width: 100%; margin: 0 0 4px 0; }
  #readout span.value { font-variant-numeric: tabular-nums; }
  #message { color: #ff8080; }
  button { background: #2e323b; color: #e6e6e6; border: 1px solid #444; border-radius: 4px; }
</style>
</head>
<body>
<div id="view"></div>
<div id="summary" class="panel">
  <h1 id="title"></h1>
  <table id="metrics"></table>
  <div id="legend"></div>
  <div id="layers"></div>
  <div id="message"></div>
</div>
<div id="timeline" class="panel">
  <input id="slider" type="range" min="0" max="0" step="1" value="0" aria-label="time">
  <div id="readout">
    <button id="play" type="button">play</button>
    t = <span class="value" id="readout-time"></span> s
    (<span class="value" id="readout-step"></span>)
    <span id="readout-frame"></span>
    <table id="readout-poses"></table>
  </div>
</div>
)page";

/// The page's own script: reads the scene, draws it, and binds the slider and the layers.
const char* const kPageScript = R"page(
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('rgbdvio-scene').textContent);
  const $ = (id) => document.getElementById(id);
  const params = {};
  for (const part of window.location.hash.replace(/^#/, '').split('&')) {
    if (!part) continue;
    const eq = part.indexOf('=');
    params[decodeURIComponent(eq < 0 ? part : part.slice(0, eq))] = eq < 0 ? '' : decodeURIComponent(part.slice(eq + 1));
  }
  const hidden = new Set((params.hide || '').split(',').filter((s) => s.length > 0));
  const byLabel = params.colour === 'label' || params.color === 'label';

  // Viridis at nine stops, 0 = no error, 1 = the largest error of the page.
  const VIRIDIS = [[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
                   [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]];
  function viridis(x) {
    const u = Math.min(Math.max(x, 0), 1) * (VIRIDIS.length - 1);
    const i = Math.min(Math.floor(u), VIRIDIS.length - 2);
    const f = u - i;
    return VIRIDIS[i].map((c, k) => (c + f * (VIRIDIS[i + 1][k] - c)) / 255);
  }
  const LABEL_COLOURS = [0xff7f0e, 0x1f9fff, 0xe040fb, 0x2ca02c, 0xd62728, 0x17becf, 0xbcbd22, 0x8c564b];
  const GT_COLOUR = 0xffffff;
  const MAP_COLOUR = 0x8fa3bf;
  const hex = (c) => '#' + c.toString(16).padStart(6, '0');
  const fmt = (v, d) => (v === null || v === undefined || !isFinite(v)) ? '–' : Number(v).toFixed(d);

  // ---- layers: every trajectory with its name in hide=, its points, colours and poses ----
  const tracks = [];
  if (D.gt) tracks.push({ name: 'gt', label: D.gt.label, path: D.gt.path, gt: true, colour: GT_COLOUR });
  D.estimates.forEach((e, i) => tracks.push({ name: 'est' + i, label: e.label, path: e.path, est: e, index: i,
                                              colour: LABEL_COLOURS[i % LABEL_COLOURS.length] }));
  let maxError = 0;
  for (const t of tracks) {
    if (t.path.err) for (const e of t.path.err) if (e !== null && e > maxError) maxError = e;
  }

  // ---- summary ----
  document.title = D.title || 'rgbdvio viewer';
  $('title').textContent = D.title || 'rgbdvio viewer';
  const metrics = $('metrics');
  const rpeNames = [];
  for (const e of D.estimates) if (e.rpe) for (const r of e.rpe) if (!rpeNames.includes(r.name)) rpeNames.push(r.name);
  if (D.estimates.length > 0) {
    let head = '<tr><th>estimate</th><th>ATE RMSE [m]</th><th>% of length</th>';
    for (const n of rpeNames) head += '<th>' + n + ' [m]</th><th>[deg]</th>';
    head += '<th>matched</th></tr>';
    metrics.insertAdjacentHTML('beforeend', head);
    D.estimates.forEach((e, i) => {
      const row = document.createElement('tr');
      row.dataset.layer = 'est' + i;
      const cells = [e.label];
      if (!e.scored) {
        cells.push(D.gt ? 'not scored' : 'no ground truth');
      } else {
        cells.push(fmt(e.ate.position_m.rmse, 3), fmt(e.ate.percent_of_length, 2));
        for (const n of rpeNames) {
          const r = e.rpe.find((x) => x.name === n);
          cells.push(r && r.translation_m ? fmt(r.translation_m.rmse, 3) : '–',
                     r && r.rotation_deg ? fmt(r.rotation_deg.rmse, 2) : '–');
        }
        cells.push(String(e.ate.matched));
      }
      for (const c of cells) {
        const td = document.createElement('td');
        td.textContent = c;
        row.appendChild(td);
      }
      if (!e.scored && e.error) row.title = e.error;
      metrics.appendChild(row);
    });
  }
  const legend = $('legend');
  if (!byLabel && maxError > 0) {
    const stops = [];
    for (let k = 0; k <= 8; ++k) stops.push('rgb(' + viridis(k / 8).map((c) => Math.round(255 * c)).join(',') + ')');
    legend.innerHTML = 'position error 0 <span id="colourbar" style="background: linear-gradient(to right, ' +
                       stops.join(',') + ')"></span> ' + fmt(maxError, 3) + ' m';
  }
  if (maxError > 0) {
    // The other colouring: the page is drawn again with colour=label set or cleared.
    const l = document.createElement('label');
    l.innerHTML = ' <input type="checkbox" id="by-label"> one colour per estimate';
    legend.appendChild(l);
    $('by-label').checked = byLabel;
    $('by-label').addEventListener('change', () => {
      const keep = window.location.hash.replace(/^#/, '').split('&')
                       .filter((p) => p && !p.startsWith('colour=') && !p.startsWith('color='));
      if ($('by-label').checked) keep.push('colour=label');
      window.location.hash = keep.join('&');
      window.location.reload();
    });
  }
  for (const e of D.estimates) {
    if (!e.scored && e.error) $('message').insertAdjacentText('beforeend', e.label + ': ' + e.error + ' ');
  }

  // ---- the scene ----
  const container = $('view');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true });
  } catch (err) {
    $('message').textContent = 'WebGL is not available: ' + err.message;
    console.error('rgbdvio viewer: WebGL is not available: ' + err.message);
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(container.clientWidth, container.clientHeight);
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x16181d);
  const lineMaterials = [];
  function lineMaterial(options) {
    const m = new THREE.LineMaterial(options);
    m.resolution.set(container.clientWidth, container.clientHeight);
    lineMaterials.push(m);
    return m;
  }

  // Bounds of the trajectories (the map may hold far outliers: it does not set the view).
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const t of tracks) {
    const p = t.path.p;
    for (let i = 0; i < p.length; i += 3) {
      for (let c = 0; c < 3; ++c) { lo[c] = Math.min(lo[c], p[i + c]); hi[c] = Math.max(hi[c], p[i + c]); }
    }
  }
  if (!isFinite(lo[0])) { lo.fill(-1); hi.fill(1); }
  const centre = lo.map((v, c) => 0.5 * (v + hi[c]));
  const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1.0);

  const grid = new THREE.GridHelper(Math.ceil(extent * 1.4), Math.ceil(extent * 1.4), 0x3a3f4a, 0x2a2e36);
  grid.rotation.x = Math.PI / 2;  // the world's z is up: the grid lies in x-y
  grid.position.set(Math.round(centre[0]), Math.round(centre[1]), lo[2]);
  scene.add(grid);

  const layerObjects = {};
  const addToLayer = (name, object) => { (layerObjects[name] = layerObjects[name] || []).push(object); scene.add(object); };

  for (const t of tracks) {
    const p = t.path.p;
    if (p.length < 6) continue;
    const colours = [];
    const n = p.length / 3;
    const flat = new THREE.Color(t.colour);
    for (let i = 0; i < n; ++i) {
      if (!t.gt && t.est.scored && !byLabel && maxError > 0) {
        const e = t.path.err[i];
        if (e === null) colours.push(0.5, 0.5, 0.5); else colours.push(...viridis(e / maxError));
      } else {
        colours.push(flat.r, flat.g, flat.b);
      }
    }
    const geometry = new THREE.LineGeometry();
    geometry.setPositions(p);
    geometry.setColors(colours);
    const line = new THREE.Line2(geometry, lineMaterial({ color: 0xffffff, linewidth: t.gt ? 2 : 3,
                                                          vertexColors: THREE.VertexColors, depthTest: !!t.gt }));
    line.renderOrder = t.gt ? 0 : 1 + t.index;  // the estimates over the ground truth, as listed
    line.computeLineDistances();
    addToLayer(t.name, line);
  }

  if (D.map.length > 0) {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(D.map, 3));
    const points = new THREE.Points(geometry, new THREE.PointsMaterial({ color: MAP_COLOUR, size: 2,
                                                                        sizeAttenuation: false }));
    addToLayer('map', points);
  }

  // Pose markers: the body axes x, y, z in red, green, blue (the ground truth's lighter).
  const axisLength = 0.08 * extent;
  for (const t of tracks) {
    if (t.path.p.length < 3) continue;
    const geometry = new THREE.LineSegmentsGeometry();
    const L = axisLength * (t.gt ? 0.8 : 1.0);
    geometry.setPositions([0, 0, 0, L, 0, 0, 0, 0, 0, 0, L, 0, 0, 0, 0, 0, 0, L]);
    const s = t.gt ? 0.55 : 0.0;
    const r = [1, s, s], g = [s, 1, s], b = [s, s, 1];
    geometry.setColors([...r, ...r, ...g, ...g, ...b, ...b]);
    const marker = new THREE.LineSegments2(geometry, lineMaterial({ color: 0xffffff, linewidth: t.gt ? 3 : 5,
                                                                    vertexColors: THREE.VertexColors,
                                                                    depthTest: false }));
    marker.renderOrder = 100;  // the poses over everything
    marker.visible = false;
    t.marker = marker;
    addToLayer(t.name, marker);
    (layerObjects.pose = layerObjects.pose || []).push(marker);
  }

  // ---- camera: an oblique 3-D view, or view=top (orthographic, +x right, +y up) ----
  const top = params.view === 'top';
  let camera;
  const W = () => container.clientWidth, H = () => container.clientHeight;
  let topCentre = [centre[0], centre[1]], span = Math.max(hi[0] - lo[0], hi[1] - lo[1], 0.5) * 1.15;
  if (params.center) {
    const c = params.center.split(',').map(Number);
    if (c.length === 2 && c.every(isFinite)) topCentre = c;
  }
  if (params.span && isFinite(Number(params.span)) && Number(params.span) > 0) span = Number(params.span);
  function fitTopCamera() {
    const k = Math.min(W(), H()) / span;
    camera.left = -W() / (2 * k); camera.right = W() / (2 * k);
    camera.top = H() / (2 * k); camera.bottom = -H() / (2 * k);
    camera.updateProjectionMatrix();
  }
  if (top) {
    camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.01, 1e6);
    camera.up.set(0, 1, 0);
    camera.position.set(topCentre[0], topCentre[1], hi[2] + 10 * extent + 10);
    camera.lookAt(topCentre[0], topCentre[1], 0);
    fitTopCamera();
  } else {
    camera = new THREE.PerspectiveCamera(45, W() / H(), 0.01 * extent, 1000 * extent);
    camera.up.set(0, 0, 1);
    const d = 0.95 * extent / Math.tan(Math.PI / 8);
    camera.position.set(centre[0] - 0.35 * d, centre[1] - 0.75 * d, centre[2] + 0.6 * d);
  }
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.set(top ? topCentre[0] : centre[0], top ? topCentre[1] : centre[1], top ? 0 : centre[2]);
  controls.enableRotate = !top;
  controls.update();

  let pending = false;
  function render() {
    pending = false;
    renderer.render(scene, camera);
  }
  function requestRender() {
    if (!pending) { pending = true; requestAnimationFrame(render); }
  }
  controls.addEventListener('change', requestRender);
  window.addEventListener('resize', () => {
    renderer.setSize(W(), H());
    for (const m of lineMaterials) m.resolution.set(W(), H());
    if (top) fitTopCamera(); else { camera.aspect = W() / H(); camera.updateProjectionMatrix(); }
    requestRender();
  });

  // ---- layer switches ----
  const layers = $('layers');
  const switches = [];
  for (const t of tracks) {
    if (t.path.p.length >= 3) switches.push([t.name, t.label, t.gt || byLabel || !t.est.scored ? t.colour : null]);
  }
  if (D.map.length > 0) switches.push(['map', 'map points (' + (D.map.length / 3) + ')', MAP_COLOUR]);
  switches.push(['pose', 'pose at the slider', null]);
  function applyVisibility() {
    for (const [name, objects] of Object.entries(layerObjects)) {
      if (name === 'pose') continue;
      for (const o of objects) o.visible = !hidden.has(name);
    }
    updatePose();
  }
  for (const [name, label, colour] of switches) {
    const l = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = !hidden.has(name);
    box.dataset.layer = name;
    box.addEventListener('change', () => {
      if (box.checked) hidden.delete(name); else hidden.add(name);
      applyVisibility();
    });
    l.appendChild(box);
    if (colour !== null) {
      const s = document.createElement('span');
      s.className = 'swatch';
      s.style.background = hex(colour);
      l.appendChild(s);
    }
    l.appendChild(document.createTextNode(label));
    layers.appendChild(l);
  }

  // ---- the time slider: the estimator's frames, else the first estimate's poses ----
  const steps = D.frames ? D.frames.t : (D.estimates.length > 0 ? D.estimates[0].path.t : (D.gt ? D.gt.path.t : []));
  const slider = $('slider');
  slider.max = String(Math.max(steps.length - 1, 0));
  // The last pose at or before time t (index), or -1.
  function poseAt(times, t) {
    let a = 0, b = times.length - 1, found = -1;
    while (a <= b) {
      const m = (a + b) >> 1;
      if (times[m] <= t + 1e-6) { found = m; a = m + 1; } else { b = m - 1; }
    }
    return found;
  }
  const posesTable = $('readout-poses');
  for (const t of tracks) {
    const row = document.createElement('tr');
    row.dataset.layer = t.name;
    row.innerHTML = '<td></td><td class="position"></td><td class="error"></td><td class="age"></td>';
    row.cells[0].textContent = t.label;
    posesTable.appendChild(row);
    t.row = row;
  }
  function updatePose() {
    const i = Number(slider.value);
    const t = steps.length > 0 ? steps[i] : 0;
    $('readout-time').textContent = fmt(t, 3);
    $('readout-step').textContent = steps.length > 0 ? (D.frames ? 'frame ' : 'pose ') + (i + 1) + ' of ' + steps.length : 'no pose';
    if (D.frames) {
      const f = D.frames;
      $('readout-frame').innerHTML = '· status <span class="value" id="readout-status"></span> · tracks ' +
                                     '<span class="value" id="readout-tracks"></span> (<span class="value" ' +
                                     'id="readout-depth"></span> with depth)' + (f.keyframe[i] ? ' · keyframe' : '');
      $('readout-status').textContent = f.status_names[f.status[i]];
      $('readout-tracks').textContent = String(f.tracks[i]);
      $('readout-depth').textContent = String(f.tracks_with_depth[i]);
    }
    for (const tr of tracks) {
      const k = poseAt(tr.path.t, t);
      const cells = tr.row.cells;
      tr.row.dataset.index = String(k);
      if (k < 0) {
        cells[1].textContent = tr.est && !tr.est.scored && D.gt ? 'not scored' : 'no pose yet';
        cells[2].textContent = '';
        cells[3].textContent = '';
        if (tr.marker) tr.marker.visible = false;
        continue;
      }
      const p = tr.path.p.slice(3 * k, 3 * k + 3), q = tr.path.q.slice(4 * k, 4 * k + 4);
      cells[1].textContent = 'p = (' + p.map((v) => fmt(v, 3)).join(', ') + ') m';
      cells[2].textContent = tr.path.err && tr.path.err[k] !== null ? 'error ' + fmt(tr.path.err[k], 3) + ' m' : '';
      const age = t - tr.path.t[k];
      cells[3].textContent = age > 0.05 ? 'pose of ' + fmt(age, 2) + ' s before' : '';
      if (tr.marker) {
        tr.marker.position.set(p[0], p[1], p[2]);
        tr.marker.quaternion.set(q[0], q[1], q[2], q[3]);
        tr.marker.visible = !hidden.has(tr.name) && !hidden.has('pose');
      }
    }
    render();  // at once: the readout and the picture change together
  }
  slider.addEventListener('input', updatePose);
  let playing = null;
  $('play').addEventListener('click', () => {
    if (playing !== null) { clearInterval(playing); playing = null; $('play').textContent = 'play'; return; }
    if (Number(slider.value) >= steps.length - 1) slider.value = '0';
    $('play').textContent = 'pause';
    const stride = Math.max(1, Math.round(steps.length / 600));
    playing = setInterval(() => {
      slider.value = String(Math.min(Number(slider.value) + stride, steps.length - 1));
      updatePose();
      if (Number(slider.value) >= steps.length - 1) $('play').click();
    }, 33);
  });
  let start = steps.length - 1;
  if (params.frame !== undefined && isFinite(Number(params.frame))) {
    const f = Math.trunc(Number(params.frame));
    start = f < 0 ? steps.length + f : Math.min(f, steps.length - 1);
  }
  slider.value = String(Math.max(start, 0));
  applyVisibility();
  render();
  document.body.dataset.ready = '1';
})();
)page";

}  // namespace rgbdvio::viewer_detail
