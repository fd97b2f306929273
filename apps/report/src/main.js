// dexpbd report: the front end. Reads the JSON embedded by `dexpbd report` (script#dexpbd-data)
// and renders the six sections. Bundled with three, uPlot and cytoscape by esbuild at build time
// (apps/report/report.cmake); nothing is fetched at view time.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import uPlot from 'uplot';
import cytoscape from 'cytoscape';

const state = { ready: false, errors: [], sections: {}, graphNodes: 0, graphEdges: 0 };
window.dexpbdReport = state;

// ---------------------------------------------------------------- small DOM helpers

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) {
    if (c === null || c === undefined) continue;
    e.appendChild(typeof c === 'string' ? document.createTextNode(c) : c);
  }
  return e;
}

function fmt(v, digits = 4) {
  if (v === null || v === undefined) return '—';
  if (typeof v === 'number') {
    if (!Number.isFinite(v)) return String(v);
    if (Number.isInteger(v)) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(3);
    return String(Number(v.toPrecision(digits)));
  }
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (Array.isArray(v)) return v.map((x) => fmt(x, digits)).join(', ');
  if (typeof v === 'object') return JSON.stringify(v);
  return String(v);
}

function badge(status) {
  const s = String(status ?? 'not run');
  const cls = s === 'not run' ? 'notrun' : s.replace(/[^a-z]/gi, '').toLowerCase();
  return el('span', { class: `badge ${cls}`, text: s });
}

function table(headers, rows, opts = {}) {
  const t = el('table', { class: 'tbl' });
  const thead = el('thead');
  const tr = el('tr');
  for (const h of headers) tr.appendChild(el('th', { text: h }));
  thead.appendChild(tr);
  t.appendChild(thead);
  const tb = el('tbody');
  for (const r of rows) {
    const row = el('tr');
    r.forEach((c, i) => {
      const td = el('td');
      if (c instanceof Node) td.appendChild(c);
      else {
        td.textContent = fmt(c);
        if (typeof c === 'number') td.className = 'num';
      }
      if (opts.mono && opts.mono.includes(i)) td.classList.add('mono');
      row.appendChild(td);
    });
    tb.appendChild(row);
  }
  t.appendChild(tb);
  return opts.scroll ? el('div', { class: 'scroll' }, t) : t;
}

function notRun(what) {
  return el('div', { class: 'notrun-box' }, badge('not run'), ' ', what);
}

function figures(items) {
  const box = el('div', { class: 'figs' });
  for (const [label, value] of items) {
    box.appendChild(el('div', { class: 'fig' }, el('div', { class: 'v', text: fmt(value) }),
      el('div', { class: 'l', text: label })));
  }
  return box;
}

function sectionBody(id) {
  return document.querySelector(`#${id} .body`);
}

const palette = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2',
  '#17becf', '#bcbd22', '#7f7f7f', '#393b79', '#e7ba52'];

// ---------------------------------------------------------------- uPlot helpers

// Draws the demonstration's segment boundaries as dashed vertical lines with their arc index.
function segmentPlugin(segments) {
  return {
    hooks: {
      draw: [(u) => {
        const ctx = u.ctx;
        ctx.save();
        ctx.strokeStyle = 'rgba(60,60,60,0.65)';
        ctx.fillStyle = 'rgba(60,60,60,0.9)';
        ctx.setLineDash([5, 4]);
        ctx.lineWidth = 1;
        ctx.font = `${11 * devicePixelRatio}px sans-serif`;
        segments.forEach((s, i) => {
          for (const t of (i === 0 ? [s[0], s[1]] : [s[1]])) {
            const x = Math.round(u.valToPos(t, 'x', true));
            ctx.beginPath();
            ctx.moveTo(x, u.bbox.top);
            ctx.lineTo(x, u.bbox.top + u.bbox.height);
            ctx.stroke();
          }
          const xm = u.valToPos((s[0] + s[1]) / 2, 'x', true);
          ctx.fillText(`arc ${i}`, xm - 14 * devicePixelRatio, u.bbox.top + 12 * devicePixelRatio);
        });
        ctx.restore();
      }],
    },
  };
}

function plotWidth(container) {
  return Math.max(400, (container.clientWidth || 1000) - 10);
}

function linePlot(container, title, xLabel, yLabel, x, series, extra = {}) {
  const opts = {
    title,
    width: plotWidth(container),
    height: extra.height ?? 220,
    scales: { x: { time: false } },
    axes: [{ label: xLabel }, { label: yLabel, size: 60 }],
    series: [{ label: xLabel }].concat(series.map((s, i) => ({
      label: s.label,
      stroke: s.color ?? palette[i % palette.length],
      width: 1.5,
      spanGaps: false,
      points: { show: extra.points ?? false },
      ...(s.opts ?? {}),
    }))),
    plugins: extra.plugins ?? [],
  };
  if (extra.axes) opts.axes = extra.axes;
  if (extra.scales) opts.scales = { ...opts.scales, ...extra.scales };
  const div = el('div', { class: 'plot' });
  container.appendChild(div);
  // eslint-disable-next-line new-cap
  return new uPlot(opts, [x].concat(series.map((s) => s.values)), div);
}

// ---------------------------------------------------------------- 1. summary

function renderSummary(data) {
  const body = sectionBody('summary');
  const m = data.meta;
  body.appendChild(el('p', {},
    'Work folder ', el('code', { text: m.workdir }), `, written ${m.generated_utc} by dexpbd ${m.dexpbd_version}. `,
    m.scene ? el('span', {}, 'Scene ', el('code', { text: m.scene }), '. ') : 'No scene. ',
    m.datasets ? el('span', {}, 'Datasets ', el('code', { text: m.datasets }), '.') : 'No datasets folder.'));
  const rows = data.stages.map((s) => {
    const figs = Object.entries(s.figures ?? {}).map(([k, v]) => `${k}: ${fmt(v)}`).join('; ');
    return [s.title, el('code', { text: s.report_file }), badge(s.present ? s.status : 'not run'),
      s.seconds ?? null, figs || (s.present ? '' : 'report file missing')];
  });
  body.appendChild(table(['stage', 'report', 'status', 'time [s]', 'key figures'], rows));
  if (data.run_summary) {
    const rs = data.run_summary;
    body.appendChild(el('h3', { text: `dexpbd run (task ${rs.task ?? '?'})` }));
    const st = (rs.stages ?? []).map((s) => [s.name, badge(s.status), s.seconds ?? null]);
    body.appendChild(table(['stage', 'status', 'time [s]'], st));
  }
  for (const w of data.warnings ?? []) body.appendChild(el('p', { class: 'note', text: `Note: ${w}` }));
}

// ---------------------------------------------------------------- 2. strategy graph

function countsText(counts) {
  const parts = Object.entries(counts ?? {}).map(([k, v]) => `${v} ${k}`);
  return parts.length ? parts.join(', ') : 'no constraints';
}

function total(counts) {
  return Object.values(counts ?? {}).reduce((a, b) => a + b, 0);
}

function constraintTable(container, title, list) {
  container.innerHTML = '';
  container.appendChild(el('h3', { text: title }));
  const types = [...new Set(list.map((c) => c[2]))].sort();
  const regions = [...new Set(list.map((c) => c[3]).filter((r) => r))].sort();
  const typeSel = el('select', {}, el('option', { value: '', text: 'all types' }),
    ...types.map((t) => el('option', { value: t, text: t })));
  const regSel = el('select', {}, el('option', { value: '', text: 'all regions' }),
    ...regions.map((t) => el('option', { value: t, text: t })));
  const text = el('input', { type: 'text', placeholder: 'name contains…', size: '24' });
  const info = el('span', { class: 'note' });
  const holder = el('div');
  const limit = 1000;
  const update = () => {
    const q = text.value.trim();
    const rows = list.filter((c) => (!typeSel.value || c[2] === typeSel.value) &&
      (!regSel.value || c[3] === regSel.value) && (!q || c[1].includes(q)));
    info.textContent = rows.length > limit ? `${rows.length} constraints, first ${limit} shown`
      : `${rows.length} constraints`;
    holder.innerHTML = '';
    holder.appendChild(table(['id', 'name', 'type', 'region', 'relaxed by'],
      rows.slice(0, limit).map((c) => [c[0], c[1], c[2], c[3] || '—', c[4] ?? 0]),
      { scroll: true, mono: [1] }));
  };
  for (const w of [typeSel, regSel]) w.addEventListener('change', update);
  text.addEventListener('input', update);
  container.appendChild(el('div', { class: 'controls' }, typeSel, regSel, text, info));
  container.appendChild(holder);
  update();
}

function renderGraph(data) {
  const body = sectionBody('graph');
  const g = data.graph;
  if (!g) {
    body.appendChild(notRun('No strategy graph (relaxed.json / strategy.json) in the work folder.'));
    return;
  }
  body.appendChild(el('p', {}, 'Graph ', el('code', { text: g.file }), `: task ${g.task}, embodiment ${g.embodiment}, `,
    `${g.nodes.length} nodes, ${g.arcs.length} arcs, ${g.num_constraints} constraints. Click a node or an arc to list its constraints.`));
  const grid = el('div', { class: 'grid2' });
  const cyDiv = el('div', { class: 'cy', id: 'cy' });
  const list = el('div', { id: 'constraint-list' });
  grid.appendChild(el('div', {}, cyDiv, el('div', { class: 'note', text: 'Node label: name, reached after [min, max] s, constraint count. Arc label: index, duration [min, max] s, constraint count.' })));
  grid.appendChild(list);
  body.appendChild(grid);

  const linear = g.arcs.every((a, i) => a.from === i && a.to === i + 1);
  const elements = [];
  g.nodes.forEach((n, i) => {
    elements.push({
      data: {
        id: `n${i}`, kind: 'node', index: i,
        label: `${i} ${n.name}\n[${fmt(n.reached_after[0], 3)}, ${fmt(n.reached_after[1], 3)}] s\n${total(n.counts)} constraints`,
      },
      position: linear ? { x: i * 190, y: (i % 2) * 40 } : undefined,
    });
  });
  g.arcs.forEach((a, i) => {
    elements.push({
      data: {
        id: `a${i}`, kind: 'arc', index: i, source: `n${a.from}`, target: `n${a.to}`,
        label: `arc ${i}: ${total(a.counts)}\n[${fmt(a.duration[0], 3)}, ${fmt(a.duration[1], 3)}] s`,
      },
    });
  });
  const cy = cytoscape({
    container: cyDiv,
    elements,
    layout: linear ? { name: 'preset', fit: true, padding: 40 } : { name: 'breadthfirst', directed: true, padding: 30 },
    style: [
      { selector: 'node', style: { 'background-color': '#3b6ea8', label: 'data(label)', 'text-wrap': 'wrap', 'font-size': 10, 'text-valign': 'bottom', 'text-margin-y': 4, width: 26, height: 26, color: '#1d232a' } },
      { selector: 'edge', style: { width: 3, 'line-color': '#9aa9b8', 'target-arrow-color': '#9aa9b8', 'target-arrow-shape': 'triangle', 'curve-style': 'bezier', label: 'data(label)', 'text-wrap': 'wrap', 'font-size': 9, 'text-background-color': '#fff', 'text-background-opacity': 0.85, 'text-background-padding': 2 } },
      { selector: ':selected', style: { 'background-color': '#d9822b', 'line-color': '#d9822b', 'target-arrow-color': '#d9822b' } },
    ],
  });
  state.cy = cy;
  state.graphNodes = cy.nodes().length;
  state.graphEdges = cy.edges().length;
  const show = (kind, index) => {
    const item = kind === 'node' ? g.nodes[index] : g.arcs[index];
    const title = kind === 'node' ? `Node ${index} (${item.name}): ${countsText(item.counts)}`
      : `Arc ${index} (${item.from} → ${item.to}): ${countsText(item.counts)}; held contacts: ${(item.held_contacts ?? []).join(', ') || 'none'}`;
    constraintTable(list, title, item.constraints);
    state.selectedGraphItem = `${kind}:${index}`;
  };
  cy.on('tap', 'node, edge', (ev) => show(ev.target.data('kind'), ev.target.data('index')));
  const first = g.nodes.length > 1 ? 1 : 0;
  cy.$(`#n${first}`).select();
  show('node', first);
  state.showGraphItem = show;
}

// ---------------------------------------------------------------- 3. demonstrations

function renderDemos(data) {
  const body = sectionBody('demos');
  const demos = data.demos ?? [];
  if (!demos.length) {
    body.appendChild(notRun('No demonstrations (demos/*.json) in the work folder.'));
    return;
  }
  const sel = el('select', {}, ...demos.map((d, i) => el('option', { value: String(i), text: d.name })));
  const info = el('span', { class: 'note' });
  const plots = el('div');
  body.appendChild(el('div', { class: 'controls' }, el('label', { text: 'demonstration' }), sel, info));
  body.appendChild(plots);
  let uplots = [];
  const draw = () => {
    for (const u of uplots) u.destroy();
    uplots = [];
    plots.innerHTML = '';
    const d = demos[Number(sel.value)];
    info.textContent = `${d.samples} samples at ${fmt(d.rate_hz)} Hz` +
      (d.stride > 1 ? `, every ${d.stride}th plotted` : '') + `; ${d.segments.length} segments (dashed lines)`;
    const plug = [segmentPlugin(d.segments)];
    for (const grp of d.groups) {
      if (!grp.series.length) continue;
      uplots.push(linePlot(plots, grp.title, 't [s]', grp.unit, d.t, grp.series, { plugins: plug }));
    }
    const pairs = d.contacts?.pairs ?? [];
    if (pairs.length) {
      const series = pairs.map((p, i) => ({
        label: p.name,
        values: p.values.map((v) => (v ? i + 1 : null)),
        opts: { width: 4 },
      }));
      uplots.push(linePlot(plots, `Contacts over time (${pairs.length} pairs, a row per pair while in contact)`, 't [s]', 'contact pair',
        d.t, series, {
          plugins: plug,
          height: Math.min(900, 150 + 18 * pairs.length),
          scales: { y: { range: [0, pairs.length + 1] } },
          axes: [{ label: 't [s]' }, {
            label: 'pair', size: 190, incrs: [1], space: 8,
            values: (u, vals) => vals.map((v) => (pairs[v - 1] ? pairs[v - 1].name : '')),
          }],
        }));
    } else {
      plots.appendChild(el('p', { class: 'note', text: 'No contacts in this demonstration.' }));
    }
  };
  sel.addEventListener('change', draw);
  draw();
}

// ---------------------------------------------------------------- 4. 3D view

function poseToMatrix(p) {
  const m = new THREE.Matrix4();
  m.compose(new THREE.Vector3(p[0], p[1], p[2]), new THREE.Quaternion(p[4], p[5], p[6], p[3]),
    new THREE.Vector3(1, 1, 1));
  return m;
}

function applyPose(obj, p) {
  obj.position.set(p[0], p[1], p[2]);
  obj.quaternion.set(p[4], p[5], p[6], p[3]);
}

const kMinSize = 0.001;  // regions thinner than 1 mm are drawn 1 mm thick

function regionMesh(region, material) {
  const v = (a) => new THREE.Vector3(a[0], a[1], a[2]);
  const alignY = (mesh, axis) => mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), v(axis).normalize());
  let mesh = null;
  if (region.type === 'box') {
    const h = region.half_extents.map((x) => Math.max(2 * x, kMinSize));
    mesh = new THREE.Mesh(new THREE.BoxGeometry(h[0], h[1], h[2]), material);
    mesh.position.copy(v(region.center));
    const q = region.quaternion_wxyz;
    mesh.quaternion.set(q[1], q[2], q[3], q[0]);
  } else if (region.type === 'sphere') {
    mesh = new THREE.Mesh(new THREE.SphereGeometry(Math.max(region.radius, kMinSize / 2), 20, 14), material);
    mesh.position.copy(v(region.center));
  } else if (region.type === 'cylinder') {
    const r = Math.max(region.radius, kMinSize / 2);
    mesh = new THREE.Mesh(new THREE.CylinderGeometry(r, r, Math.max(2 * region.half_height, kMinSize), 24), material);
    mesh.position.copy(v(region.center));
    alignY(mesh, region.axis);
  } else if (region.type === 'cone_cut') {
    const tan = Math.tan(region.half_angle);
    const h = Math.max(region.far - region.near, kMinSize);
    const rTop = Math.max(region.far * tan, kMinSize / 2);
    const rBottom = Math.max(region.near * tan, 0);
    mesh = new THREE.Mesh(new THREE.CylinderGeometry(rTop, rBottom, h, 24), material);
    const axis = v(region.axis).normalize();
    mesh.position.copy(v(region.apex).addScaledVector(axis, (region.near + region.far) / 2));
    alignY(mesh, region.axis);
  }
  return mesh;
}

function lerpPose(poses, i, f) {
  const a = poses[i];
  const b = poses[Math.min(i + 1, poses.length - 1)];
  if (!a) return b;
  if (!b || f === 0) return a;
  const qa = new THREE.Quaternion(a[4], a[5], a[6], a[3]);
  const qb = new THREE.Quaternion(b[4], b[5], b[6], b[3]);
  qa.slerp(qb, f);
  return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]), qa.w, qa.x, qa.y, qa.z];
}

function findIndex(t, time) {
  // last index with t[i] <= time
  let lo = 0;
  let hi = t.length - 1;
  if (time <= t[0]) return [0, 0];
  if (time >= t[hi]) return [hi, 0];
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (t[mid] <= time) lo = mid; else hi = mid;
  }
  return [lo, (time - t[lo]) / Math.max(t[lo + 1] - t[lo], 1e-12)];
}

function render3D(data) {
  const body = sectionBody('view3d');
  const s = data.scene3d;
  if (!s || (!s.objects.length && !s.demo && !s.run)) {
    body.appendChild(notRun('Nothing to draw: no object meshes, demonstration or simulated run found.'));
    return;
  }
  const wrap = el('div', { class: 'view3d-wrap', id: 'view3d-canvas' });
  const legend = el('div', { class: 'legend3d' });
  wrap.appendChild(legend);

  // Controls.
  const timelines = [];
  if (s.run) timelines.push(['run', `simulated run (${s.run.file})`]);
  if (s.demo) timelines.push(['demo', `demonstration ${s.demo.name}`]);
  const tlSel = el('select', {}, ...timelines.map(([v, l]) => el('option', { value: v, text: l })));
  const regionKeys = (s.regions ?? []).map((r, i) => el('option', { value: String(i), text: `${r.label} (${r.items.length} position constraints)` }));
  const regSel = el('select', {}, el('option', { value: '-1', text: 'no regions' }), ...regionKeys);
  const typeSel = el('select', {}, ...['box', 'sphere', 'cylinder', 'cone_cut', 'all'].map((t) => el('option', { value: t, text: t })));
  const filt = el('input', { type: 'text', placeholder: 'name contains…', size: '22', value: s.default_region_filter ?? '' });
  const maxIn = el('input', { type: 'number', value: '60', min: '1', max: '2000', style: 'width:70px' });
  const regInfo = el('span', { class: 'note' });
  const playBtn = el('button', { type: 'button', text: 'Play' });
  const slider = el('input', { type: 'range', min: '0', max: '1000', value: '0', step: '1' });
  const timeLbl = el('span', { class: 'mono' });
  const speedSel = el('select', {}, ...['0.25', '0.5', '1', '2', '4'].map((v) => el('option', { value: v, text: `${v}x` })));
  speedSel.value = '1';
  const tipsChk = el('input', { type: 'checkbox', checked: '' });
  const robotChk = el('input', { type: 'checkbox', checked: '' });
  body.appendChild(el('div', { class: 'controls' }, el('label', { text: 'replay' }), tlSel, playBtn, slider, timeLbl,
    el('label', { text: 'speed' }), speedSel));
  body.appendChild(el('div', { class: 'controls' }, el('label', { text: 'regions of' }), regSel, typeSel, filt,
    el('label', { text: 'at most' }), maxIn, regInfo));
  body.appendChild(el('div', { class: 'controls' }, el('label', {}, tipsChk, ' demonstrated fingertip paths'),
    el('label', {}, robotChk, ' robot links (simulated run)')));
  body.appendChild(wrap);
  body.appendChild(el('p', {
    class: 'note',
    text: 'Regions are the position constraints of the selected node/arc (p_BA in region F, drawn in frame b posed as in the first demonstration at the node\'s sample; arcs: at the segment\'s first sample). ' +
      'Orientation constraints live in rotation-vector space and are not drawn. Regions thinner than 1 mm are drawn 1 mm thick. ' +
      'Demonstration and simulated run each use their own world frame (the recording table / the scene). Drag to rotate, scroll to zoom, right-drag to pan.',
  }));
  if (s.notes) for (const n of s.notes) body.appendChild(el('p', { class: 'note', text: n }));

  // Scene.
  const width = wrap.clientWidth || 1000;
  const height = wrap.clientHeight || 560;
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(width, height);
  renderer.setClearColor(0xeef2f6);
  wrap.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, width / height, 0.005, 50);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  scene.add(new THREE.AmbientLight(0xffffff, 0.55));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(1.5, -1.0, 3.0);
  scene.add(sun);
  const fill = new THREE.DirectionalLight(0xffffff, 0.5);
  fill.position.set(-1.5, 1.5, 1.0);
  scene.add(fill);
  const axes = new THREE.AxesHelper(0.15);
  scene.add(axes);

  const bbox = new THREE.Box3();
  if (s.table) {
    const t = s.table;
    const geo = new THREE.BoxGeometry(t.size[0], t.size[1], t.size[2]);
    const mesh = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ color: 0xc8b79a }));
    const g = new THREE.Group();
    applyPose(g, t.pose);
    mesh.position.set(0, 0, -t.size[2] / 2);
    g.add(mesh);
    scene.add(g);
    const grid = new THREE.GridHelper(Math.max(t.size[0], t.size[1]), 16, 0x9c8d74, 0xb0a386);
    grid.rotation.x = Math.PI / 2;
    grid.position.z = 0.0005;
    g.add(grid);
  }
  for (const o of s.obstacles ?? []) {
    const mesh = new THREE.Mesh(new THREE.BoxGeometry(o.box[0], o.box[1], o.box[2]),
      new THREE.MeshLambertMaterial({ color: 0x8899aa, transparent: true, opacity: 0.6 }));
    applyPose(mesh, o.pose);
    scene.add(mesh);
  }
  const objects = {};
  s.objects.forEach((o, i) => {
    const geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.Float32BufferAttribute(o.positions, 3));
    geo.setIndex(o.indices);
    geo.computeVertexNormals();
    const color = [0x4f86c6, 0xe0a03a, 0x6aa84f, 0xb45f9e][i % 4];
    const mesh = new THREE.Mesh(geo, new THREE.MeshStandardMaterial({ color, roughness: 0.6, metalness: 0.05 }));
    const grp = new THREE.Group();
    grp.add(mesh);
    grp.add(new THREE.AxesHelper(0.05));
    if (o.start_pose) applyPose(grp, o.start_pose);
    scene.add(grp);
    objects[o.name] = grp;
  });

  // Demonstrated fingertip paths (static lines) and the current fingertip points.
  const tipGroup = new THREE.Group();
  scene.add(tipGroup);
  const tipNames = [];
  const tipDots = [];
  if (s.demo) {
    s.demo.tips.forEach((tp, i) => {
      const color = new THREE.Color(palette[i % palette.length]);
      let seg = [];
      const flush = () => {
        if (seg.length >= 2) {
          const geo = new THREE.BufferGeometry().setFromPoints(seg.map((p) => new THREE.Vector3(p[0], p[1], p[2])));
          tipGroup.add(new THREE.Line(geo, new THREE.LineBasicMaterial({ color })));
        }
        seg = [];
      };
      for (const p of tp.points) {
        if (p) { seg.push(p); bbox.expandByPoint(new THREE.Vector3(p[0], p[1], p[2])); } else flush();
      }
      flush();
      const dot = new THREE.Mesh(new THREE.SphereGeometry(0.006, 12, 8), new THREE.MeshBasicMaterial({ color }));
      scene.add(dot);
      tipDots.push([dot, tp.points]);
      tipNames.push([tp.name, palette[i % palette.length]]);
    });
  }
  // Robot of the simulated run: a skeleton through the link origins and points at its tips.
  let robotLines = null;
  let robotPoints = null;
  const robotTips = [];
  if (s.run && s.run.links && s.run.links.length) {
    const geo = new THREE.BufferGeometry();
    const n = s.run.link_parent.filter((p) => p >= 0).length;
    geo.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(n * 6), 3));
    robotLines = new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ color: 0x333333 }));
    scene.add(robotLines);
    // The link origins as points (a line is one pixel wide in WebGL).
    const pgeo = new THREE.BufferGeometry();
    pgeo.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(s.run.link_parent.length * 3), 3));
    robotPoints = new THREE.Points(pgeo, new THREE.PointsMaterial({ color: 0x555555, size: 5, sizeAttenuation: false }));
    scene.add(robotPoints);
    for (const tp of s.run.tips ?? []) {
      const dot = new THREE.Mesh(new THREE.SphereGeometry(0.007, 12, 8), new THREE.MeshBasicMaterial({ color: 0xd62728 }));
      scene.add(dot);
      robotTips.push([dot, tp.points]);
    }
  }

  // Camera: frame the objects, the fingertip paths and the middle of the table, from the
  // robot's side (-x) and above.
  for (const g of Object.values(objects)) bbox.expandByObject(g);
  if (s.run && s.run.links && s.run.links.length) {
    const lp = s.run.links[0];
    for (let k = 0; k + 2 < lp.length; k += 3) bbox.expandByPoint(new THREE.Vector3(lp[k], lp[k + 1], lp[k + 2]));
  }
  if (s.table) {
    const c = new THREE.Vector3(s.table.pose[0], s.table.pose[1], s.table.pose[2]);
    bbox.expandByPoint(c.clone().add(new THREE.Vector3(-0.25, -0.25, 0)));
    bbox.expandByPoint(c.clone().add(new THREE.Vector3(0.25, 0.25, 0.25)));
  }
  if (bbox.isEmpty()) bbox.set(new THREE.Vector3(-0.5, -0.5, 0), new THREE.Vector3(0.5, 0.5, 1));
  const center = bbox.getCenter(new THREE.Vector3());
  const size = Math.max(bbox.getSize(new THREE.Vector3()).length(), 0.3);
  controls.target.copy(center);
  camera.position.set(center.x - 0.4 * size, center.y - 0.55 * size, center.z + 0.35 * size);
  camera.lookAt(center);
  controls.update();

  // Regions.
  const regionGroup = new THREE.Group();
  scene.add(regionGroup);
  const regionColors = { box: 0x2ca02c, sphere: 0x1f77b4, cylinder: 0x9467bd, cone_cut: 0xff7f0e };
  const names = new Map();
  for (const item of (data.graph ? data.graph.nodes.concat(data.graph.arcs) : [])) for (const c of item.constraints) names.set(c[0], c[1]);
  const nameOf = (id) => names.get(id) ?? `constraint ${id}`;
  const drawRegions = () => {
    regionGroup.children.slice().forEach((c) => {
      regionGroup.remove(c);
      c.traverse((x) => { if (x.geometry) x.geometry.dispose(); });
    });
    const idx = Number(regSel.value);
    if (idx < 0) { regInfo.textContent = ''; return; }
    const r = s.regions[idx];
    const q = filt.value.trim();
    const max = Math.max(1, Number(maxIn.value) || 60);
    const items = r.items.filter((it) => (typeSel.value === 'all' || it[2].type === typeSel.value) && (!q || nameOf(it[0]).includes(q)));
    let drawn = 0;
    for (const it of items.slice(0, max)) {
      const pose = r.frames[it[1]];
      if (!pose) continue;
      const mat = new THREE.MeshLambertMaterial({
        color: regionColors[it[2].type] ?? 0x888888, transparent: true, opacity: 0.22, depthWrite: false, side: THREE.DoubleSide,
      });
      const mesh = regionMesh(it[2], mat);
      if (!mesh) continue;
      const frame = new THREE.Group();
      frame.matrixAutoUpdate = false;
      frame.matrix.copy(poseToMatrix(pose));
      frame.add(mesh);
      const edges = new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry, 25),
        new THREE.LineBasicMaterial({ color: regionColors[it[2].type] ?? 0x888888, transparent: true, opacity: 0.6 }));
      edges.position.copy(mesh.position);
      edges.quaternion.copy(mesh.quaternion);
      frame.add(edges);
      regionGroup.add(frame);
      drawn += 1;
    }
    regInfo.textContent = `${drawn} drawn of ${items.length} matching (${r.items.length} in ${r.label})`;
    state.regionsDrawn = drawn;
  };
  for (const w of [regSel, typeSel, maxIn]) w.addEventListener('change', drawRegions);
  filt.addEventListener('input', drawRegions);
  if (s.regions && s.regions.length) regSel.value = String(s.default_region ?? 0);
  drawRegions();

  // Replay.
  let playing = false;
  let time = 0;
  let last = null;
  const timeline = () => (tlSel.value === 'run' ? s.run : s.demo);
  const setTime = (t) => {
    const tl = timeline();
    if (!tl || !tl.t.length) return;
    const t0 = tl.t[0];
    const t1 = tl.t[tl.t.length - 1];
    time = Math.min(Math.max(t, t0), t1);
    const [i, f] = findIndex(tl.t, time);
    for (const [name, poses] of Object.entries(tl.objects ?? {})) {
      const g = objects[name];
      if (!g) continue;
      const p = lerpPose(poses, i, f);
      if (p) { applyPose(g, p); g.visible = true; } else g.visible = false;
    }
    const isRun = tlSel.value === 'run';
    tipGroup.visible = tipsChk.checked;
    for (const [dot, pts] of tipDots) {
      const p = isRun ? null : pts[i];
      dot.visible = !!p && tipsChk.checked;
      if (p) dot.position.set(p[0], p[1], p[2]);
    }
    if (robotLines) {
      robotLines.visible = isRun && robotChk.checked;
      if (isRun) {
        const lp = s.run.links[i];
        const pos = robotLines.geometry.attributes.position;
        let k = 0;
        s.run.link_parent.forEach((p, l) => {
          if (p < 0) return;
          pos.setXYZ(k++, lp[3 * p], lp[3 * p + 1], lp[3 * p + 2]);
          pos.setXYZ(k++, lp[3 * l], lp[3 * l + 1], lp[3 * l + 2]);
        });
        pos.needsUpdate = true;
        robotLines.geometry.computeBoundingSphere();
        const pp = robotPoints.geometry.attributes.position;
        for (let l = 0; l < s.run.link_parent.length; ++l) pp.setXYZ(l, lp[3 * l], lp[3 * l + 1], lp[3 * l + 2]);
        pp.needsUpdate = true;
        robotPoints.geometry.computeBoundingSphere();
      }
      robotPoints.visible = robotLines.visible;
    }
    for (const [dot, pts] of robotTips) {
      const p = isRun ? pts[i] : null;
      dot.visible = !!p && robotChk.checked;
      if (p) dot.position.set(p[0], p[1], p[2]);
    }
    slider.value = String(Math.round(1000 * (time - t0) / Math.max(t1 - t0, 1e-9)));
    timeLbl.textContent = `t = ${time.toFixed(2)} s / ${t1.toFixed(2)} s`;
  };
  slider.addEventListener('input', () => {
    const tl = timeline();
    if (!tl) return;
    const t0 = tl.t[0];
    const t1 = tl.t[tl.t.length - 1];
    setTime(t0 + (Number(slider.value) / 1000) * (t1 - t0));
  });
  tlSel.addEventListener('change', () => setTime(timeline()?.t[0] ?? 0));
  for (const c of [tipsChk, robotChk]) c.addEventListener('change', () => setTime(time));
  playBtn.addEventListener('click', () => {
    playing = !playing;
    playBtn.textContent = playing ? 'Pause' : 'Play';
    last = null;
  });
  legend.appendChild(el('span', { text: 'regions:' }));
  for (const [k, c] of Object.entries(regionColors)) {
    legend.appendChild(el('span', { class: 'sw', style: `background:#${c.toString(16).padStart(6, '0')}` }));
    legend.appendChild(document.createTextNode(k));
  }
  if (tipNames.length) {
    legend.appendChild(el('br'));
    legend.appendChild(el('span', { text: 'fingertips:' }));
    for (const [n, c] of tipNames) {
      legend.appendChild(el('span', { class: 'sw', style: `background:${c}` }));
      legend.appendChild(document.createTextNode(n));
    }
  }
  setTime(timeline()?.t[0] ?? 0);

  const loop = (now) => {
    if (playing) {
      if (last !== null) {
        const tl = timeline();
        const next = time + ((now - last) / 1000) * Number(speedSel.value);
        if (tl && next >= tl.t[tl.t.length - 1]) setTime(tl.t[0]); else setTime(next);
      }
      last = now;
    }
    controls.update();
    renderer.render(scene, camera);
    requestAnimationFrame(loop);
  };
  renderer.render(scene, camera);
  requestAnimationFrame(loop);
  const onResize = () => {
    const w = wrap.clientWidth || width;
    camera.aspect = w / height;
    camera.updateProjectionMatrix();
    renderer.setSize(w, height);
  };
  window.addEventListener('resize', onResize);
  state.view3d = { setTime, play: () => playBtn.click(), regionSelect: regSel, timelineSelect: tlSel };
}

// ---------------------------------------------------------------- 5. generalisation

function outcomeRow(label, o) {
  if (!o) return [label, null, null, null, null];
  return [label, o.constraints ?? null, `${o.successes ?? '?'}/${o.problems ?? '?'}`, o.success_rate ?? null, o.objective ?? null];
}

function renderGeneralize(data) {
  const body = sectionBody('generalize');
  const g = data.generalize;
  if (!g) {
    body.appendChild(notRun('No generalisation (general.json + generalize_report.json) in the work folder.'));
    return;
  }
  body.appendChild(figures([
    ['status', g.status], ['iterations', g.iterations], ['stop reason', g.stop_reason],
    ['constraints before', g.constraints?.before?.total ?? null], ['constraints after', g.constraints?.after?.total ?? null],
    ['wall time [s]', g.wall_time_s], ['planning runs', g.evaluations],
  ]));
  const hist = (g.objective_per_iteration ?? []).slice();
  const before = g.training?.before;
  // Iteration 0: the initial state (every candidate set), from the training outcome before.
  if (before && !hist.some((h) => h.iteration === 0)) hist.unshift({ iteration: 0, best_objective: before.objective, best_constraints: before.constraints });
  if (hist.length) {
    const x = hist.map((h) => h.iteration);
    linePlot(body, 'Objective and constraint count per iteration (best state; iteration 0: all candidates)', 'iteration', 'objective',
      x, [
        { label: 'best objective', values: hist.map((h) => h.best_objective ?? null), opts: { width: 2.5 } },
        { label: 'constraints kept', values: hist.map((h) => h.best_constraints ?? null), opts: { scale: 'n', dash: [6, 4] } },
      ], {
        points: true,
        scales: { n: { auto: true } },
        axes: [{ label: 'iteration', incrs: [1, 2, 5, 10, 20, 50, 100, 200, 500] }, { label: 'objective', size: 60 },
          { scale: 'n', side: 1, label: 'constraints', size: 60, grid: { show: false } }],
      });
  } else {
    body.appendChild(el('p', { class: 'note', text: 'The report has no iterations.' }));
  }
  body.appendChild(el('h3', { text: 'Success before (all candidates) and after (best state)' }));
  body.appendChild(table(['problems', 'constraints', 'solved', 'success rate', 'objective'], [
    outcomeRow('training, before', g.training?.before), outcomeRow('training, after', g.training?.after),
    outcomeRow('held-out, before', g.holdout?.before), outcomeRow('held-out, after', g.holdout?.after),
  ]));
  if (!g.holdout) body.appendChild(el('p', { class: 'note', text: 'No held-out problems were evaluated.' }));
  const removed = g.removed ?? [];
  if (removed.length) {
    body.appendChild(el('h3', { text: `Removed constraints (${removed.length})` }));
    body.appendChild(table(['id', 'name', 'details'], removed.slice(0, 500).map((r) => (typeof r === 'object'
      ? [r.id ?? null, r.name ?? '', Object.entries(r).filter(([k]) => k !== 'id' && k !== 'name').map(([k, v]) => `${k}: ${fmt(v)}`).join('; ')]
      : [r, '', ''])), { scroll: true, mono: [1] }));
  }
}

// ---------------------------------------------------------------- 6. planning and execution

function renderPlanning(data) {
  const body = sectionBody('planning');
  const p = data.plan;
  body.appendChild(el('h3', { text: 'Plan (dexpbd plan)' }));
  if (!p) {
    body.appendChild(notRun('No plan (plan.json / plan_report.json) in the work folder.'));
  } else {
    body.appendChild(figures([
      ['success', p.success], ['planning time [s]', p.planning_time_s], ['subgoals reached', p.subgoals_reached],
      ['segments', (p.segments ?? []).length], ['backtracks', p.backtracks], ['independent check', p.check_ok],
    ]));
    if (p.message) body.appendChild(el('p', { class: 'note', text: `Planner: ${p.message}` }));
    if ((p.subgoals ?? []).length) {
      body.appendChild(table(['node', 'subgoal', 'reached'], p.subgoals.map((s) => [s.node, s.name, badge(s.reached ? 'ok' : 'failed')])));
    }
    if ((p.segments ?? []).length) {
      body.appendChild(table(['segment', 'kind', 'arc', 'from → to', 'waypoints', 'planning time [s]', 'attempts', 'path / goal / object constraints'],
        p.segments.map((s, i) => [i, s.kind, s.arc ?? null, `${s.from} → ${s.to}`, s.waypoints, s.planning_time_s ?? null,
          s.attempts ?? null, `${s.path_constraints} / ${s.goal_constraints} / ${s.object_constraints}`])));
    }
  }
  const e = data.execute;
  body.appendChild(el('h3', { text: 'Execution in physics (dexpbd execute)' }));
  if (!e) {
    body.appendChild(notRun('No execution (execute_report.json / run/) in the work folder.'));
    return;
  }
  body.appendChild(figures([
    ['status', e.status], ['success', e.success], ['attempts', e.attempts],
    ['simulated time [s]', e.simulated_time_s], ['wall time [s]', e.wall_time_s],
    ['held', e.held], ['violated', e.violated], ['skipped', e.skipped],
    ['object constraints', e.object_constraints], ['object violated', e.object_violated],
  ]));
  if (e.worst_object_violation) body.appendChild(el('p', { class: 'note' }, 'Worst object violation: ', el('code', { text: e.worst_object_violation }), ' (a run succeeds when every object constraint holds).'));
  if ((e.segments ?? []).length) {
    body.appendChild(table(['segment', 'kind', 'arc', 'motion [s]', 'hold [s]', 'max tracking error [rad or m]'],
      e.segments.map((s, i) => [i, s.kind, s.arc ?? null, s.motion_s ?? null, s.hold_s ?? null, s.max_tracking_error ?? null])));
  }
  const cols = e.validation_columns ?? [];
  const rows = (e.validation ?? []).map((r) => (Array.isArray(r) ? Object.fromEntries(cols.map((c, i) => [c, r[i]])) : r));
  body.appendChild(el('h3', { text: `Validation on the simulated run (${e.validation_file ?? 'no validation file'})` }));
  if (e.validation_total > rows.length) body.appendChild(el('p', { class: 'note', text: `${rows.length} of ${e.validation_total} rows kept (object and force rows first).` }));
  if (!rows.length) {
    body.appendChild(el('p', { class: 'note', text: 'No validation rows.' }));
    return;
  }
  const onlyBad = el('input', { type: 'checkbox' });
  const cls = el('select', {}, el('option', { value: '', text: 'all classes' }),
    ...[...new Set(rows.map((r) => r.class))].map((c) => el('option', { value: c, text: c })));
  const info = el('span', { class: 'note' });
  const holder = el('div');
  body.appendChild(el('div', { class: 'controls' }, el('label', {}, onlyBad, ' violated only'), cls, info));
  body.appendChild(holder);
  const update = () => {
    const sel = rows.filter((r) => (!onlyBad.checked || !r.held) && (!cls.value || r.class === cls.value));
    info.textContent = `${sel.length} of ${rows.length} rows (${rows.filter((r) => !r.held).length} violated)` +
      (sel.length > 2000 ? ', first 2000 shown' : '');
    holder.innerHTML = '';
    holder.appendChild(table(['id', 'constraint', 'arc', 'where', 'class', 'held', 'distance', 'violated by', 't worst [s]'],
      sel.slice(0, 2000).map((r) => [r.id, r.name, r.arc ?? null, r.where ?? '', r.class ?? '', badge(r.held ? 'ok' : 'violated'),
        r.distance ?? null, r.violated_by ?? null, r.t_worst ?? null]), { scroll: true, mono: [1] }));
  };
  onlyBad.addEventListener('change', update);
  cls.addEventListener('change', update);
  update();
}

// ---------------------------------------------------------------- main

function main() {
  let data;
  try {
    data = JSON.parse(document.getElementById('dexpbd-data').textContent);
  } catch (e) {
    document.querySelector('main').prepend(el('p', { class: 'err', text: `The report's data could not be read: ${e}` }));
    throw e;
  }
  state.data = data;
  const sections = [['summary', renderSummary], ['graph', renderGraph], ['demos', renderDemos],
    ['view3d', render3D], ['generalize', renderGeneralize], ['planning', renderPlanning]];
  for (const [id, fn] of sections) {
    try {
      fn(data);
      state.sections[id] = 'ok';
    } catch (e) {
      state.sections[id] = `error: ${e}`;
      state.errors.push(`${id}: ${e}`);
      sectionBody(id).appendChild(el('p', { class: 'err', text: `This section failed to render: ${e}` }));
      console.error(`dexpbd report: section ${id} failed`, e);
    }
  }
  state.ready = true;
}

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', main);
else main();
