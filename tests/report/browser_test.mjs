// Browser test of `dexpbd report` (tests/report/tests.cmake): writes the report of a work
// folder made by the real pipeline (make_workdir.sh), opens it in headless Chromium (driven by
// playwright-core, the system browser, no download) and fails on any console error, page error
// or network request; checks every section rendered, the graph's node and arc counts against
// the strategy graph file, that a click on a node lists its constraints, that the 3D canvas is
// not blank and that the replay moves; takes a screenshot of each section. Also: the report of
// an empty folder (every stage "not run", still no error) and bad input (exit code 2 naming the
// file).
//   node browser_test.mjs --dexpbd BIN --workdir DIR --datasets DIR --modules DIR
//        --chromium /usr/bin/chromium --screenshots DIR
import { spawnSync } from 'node:child_process';
import { mkdirSync, readFileSync, writeFileSync, rmSync, statSync, copyFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const k of ['dexpbd', 'workdir', 'datasets', 'modules', 'chromium', 'screenshots']) {
  if (!args[k]) {
    console.error(`browser_test.mjs: --${k} is required`);
    process.exit(2);
  }
}
const { chromium } = createRequire(path.join(path.resolve(args.modules), 'package.json'))('playwright-core');

const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
}

function dexpbd(...a) {
  const r = spawnSync(args.dexpbd, a, { encoding: 'utf8' });
  return { code: r.status, out: r.stdout, err: r.stderr };
}

mkdirSync(args.screenshots, { recursive: true });
const W = path.resolve(args.workdir);
const html = path.join(W, 'report.html');

// ---- 1. the report of the fixture work folder
const t0 = Date.now();
const r = dexpbd('report', W, '-o', html, '--report', path.join(W, 'report_report.json'),
  '--datasets', args.datasets, '--scene', path.join(args.datasets, 'scenes', 'spoon_lift_synth.json'));
check(r.code === 0, `dexpbd report exits 0 (got ${r.code}) ${r.err}`);
console.log(r.out.trim(), `(${((Date.now() - t0) / 1000).toFixed(1)} s)`);
const bytes = statSync(html).size;
console.log(`report.html: ${(bytes / 1e6).toFixed(2)} MB`);
const rep = JSON.parse(readFileSync(path.join(W, 'report_report.json'), 'utf8'));
check(rep.command === 'report' && rep.status === 'ok' && rep.bytes === bytes, 'report_report.json: command, status, bytes');
const graphFile = path.join(W, 'relaxed.json');
const graph = JSON.parse(readFileSync(graphFile, 'utf8'));

// ---- 2. bad input: exit code 2 naming the file
const bad = path.join(path.dirname(W), 'report_bad_input');
rmSync(bad, { recursive: true, force: true });
mkdirSync(bad, { recursive: true });
copyFileSync(path.join(W, 'synth_report.json'), path.join(bad, 'synth_report.json'));
writeFileSync(path.join(bad, 'plan_report.json'), '{"command": "plan", "status": ');
const rb = dexpbd('report', bad, '-o', path.join(bad, 'report.html'), '--datasets', args.datasets);
check(rb.code === 2, `unparseable plan_report.json: exit code 2 (got ${rb.code})`);
check(/plan_report\.json/.test(rb.err), `the error names the file: ${rb.err.trim()}`);
let exists = true;
try { statSync(path.join(bad, 'report.html')); } catch { exists = false; }
check(!exists, 'no HTML written on bad input');
const rm = dexpbd('report', path.join(bad, 'missing'), '-o', path.join(bad, 'x.html'));
check(rm.code === 2, `a missing work folder: exit code 2 (got ${rm.code})`);

// ---- 3. an empty work folder: every stage "not run"
const empty = path.join(path.dirname(W), 'report_empty');
rmSync(empty, { recursive: true, force: true });
mkdirSync(empty, { recursive: true });
const re = dexpbd('report', empty, '-o', path.join(empty, 'report.html'), '--datasets', args.datasets);
check(re.code === 0, `empty work folder: exit code 0 (got ${re.code}) ${re.err}`);

// ---- browser
const browser = await chromium.launch({
  executablePath: args.chromium,
  headless: true,
  // --headless is added by playwright; WebGL runs on SwiftShader (software) without a GPU.
  args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--no-first-run',
    '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
});

async function openReport(file, label) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('request', (q) => {
    const u = q.url();
    if (!u.startsWith('file:') && !u.startsWith('data:') && !u.startsWith('blob:')) problems.push(`network request: ${u}`);
  });
  await page.goto(pathToFileURL(file).href, { waitUntil: 'load' });
  await page.waitForFunction(() => window.dexpbdReport && window.dexpbdReport.ready, null, { timeout: 60000 });
  await page.waitForTimeout(500);
  return { page, problems, label };
}

// PNG screenshot -> statistics of its pixels, decoded by the browser itself.
async function pixelStats(page, png) {
  return page.evaluate(async (b64) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let sum = 0; let sum2 = 0; let n = 0;
    const colours = new Set();
    const bg = [0xee, 0xf2, 0xf6];  // the renderer's clear colour (main.js)
    let nonBg = 0;
    for (let i = 0; i < d.length; i += 4) {
      const v = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
      sum += v; sum2 += v * v; n += 1;
      if (colours.size < 5000) colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
      if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 24) nonBg += 1;
    }
    const mean = sum / n;
    return { width: c.width, height: c.height, std: Math.sqrt(Math.max(sum2 / n - mean * mean, 0)), colours: colours.size, nonBackground: nonBg / n };
  }, png.toString('base64'));
}

async function pixelDifference(page, a, b) {
  return page.evaluate(async ([x, y]) => {
    const load = async (b64) => {
      const img = new Image();
      img.src = `data:image/png;base64,${b64}`;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width; c.height = img.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(img, 0, 0);
      return ctx.getImageData(0, 0, c.width, c.height).data;
    };
    const da = await load(x);
    const db = await load(y);
    let changed = 0;
    const n = Math.min(da.length, db.length);
    for (let i = 0; i < n; i += 4) {
      if (Math.abs(da[i] - db[i]) + Math.abs(da[i + 1] - db[i + 1]) + Math.abs(da[i + 2] - db[i + 2]) > 30) changed += 1;
    }
    return changed / (n / 4);
  }, [a.toString('base64'), b.toString('base64')]);
}

try {
  // ---- the full report
  const { page, problems } = await openReport(html, 'full');
  const st = await page.evaluate(() => ({ sections: window.dexpbdReport.sections, errors: window.dexpbdReport.errors, nodes: window.dexpbdReport.graphNodes, edges: window.dexpbdReport.graphEdges }));
  for (const id of ['summary', 'graph', 'demos', 'view3d', 'generalize', 'planning']) check(st.sections[id] === 'ok', `section ${id} rendered (${st.sections[id]})`);
  check(st.nodes === graph.nodes.length, `graph shows ${st.nodes} nodes, the graph file has ${graph.nodes.length}`);
  check(st.edges === graph.arcs.length, `graph shows ${st.edges} arcs, the graph file has ${graph.arcs.length}`);
  const domNodes = await page.evaluate(() => window.dexpbdReport.cy.nodes().filter((n) => n.visible()).length);
  check(domNodes === graph.nodes.length, `cytoscape draws ${domNodes} visible nodes`);

  // Click node 2 on the canvas: its constraints are listed.
  const target = Math.min(2, graph.nodes.length - 1);
  const pos = await page.evaluate((i) => {
    const cy = window.dexpbdReport.cy;
    const p = cy.$(`#n${i}`).renderedPosition();
    const box = cy.container().getBoundingClientRect();
    return { x: box.left + p.x, y: box.top + p.y };
  }, target);
  await page.locator('#cy').scrollIntoViewIfNeeded();
  const pos2 = await page.evaluate((i) => {
    const cy = window.dexpbdReport.cy;
    const p = cy.$(`#n${i}`).renderedPosition();
    const box = cy.container().getBoundingClientRect();
    return { x: box.left + p.x, y: box.top + p.y };
  }, target);
  await page.mouse.click(pos2.x ?? pos.x, pos2.y ?? pos.y);
  await page.waitForTimeout(300);
  const listed = await page.evaluate(() => ({
    title: document.querySelector('#constraint-list h3')?.textContent ?? '',
    rows: document.querySelectorAll('#constraint-list tbody tr').length,
    sel: window.dexpbdReport.selectedGraphItem,
  }));
  const expectRows = Math.min(1000, graph.nodes[target].constraints.length);
  check(listed.sel === `node:${target}` && listed.title.startsWith(`Node ${target}`), `click on node ${target} selects it (${listed.sel}: ${listed.title.slice(0, 60)})`);
  check(listed.rows === expectRows, `node ${target} lists ${listed.rows} constraints (expected ${expectRows})`);

  // Screenshots of every section (the sticky header would cover their tops).
  await page.addStyleTag({ content: 'header.top { position: static !important; }' });
  const sections = ['summary', 'graph', 'demos', 'view3d', 'generalize', 'planning'];
  for (let i = 0; i < sections.length; ++i) {
    const loc = page.locator(`#${sections[i]}`);
    await loc.scrollIntoViewIfNeeded();
    await page.waitForTimeout(200);
    await loc.screenshot({ path: path.join(args.screenshots, `${i + 1}_${sections[i]}.png`) });
  }

  // 3D: not blank, and the replay changes the picture.
  const canvas = page.locator('#view3d-canvas canvas');
  await canvas.scrollIntoViewIfNeeded();
  await page.evaluate(() => window.dexpbdReport.view3d.setTime(0));
  await page.waitForTimeout(300);
  const shot0 = await canvas.screenshot();
  const stats = await pixelStats(page, shot0);
  console.log('3D canvas pixels:', JSON.stringify(stats));
  check(stats.width > 300 && stats.height > 300, `3D canvas size ${stats.width}x${stats.height}`);
  check(stats.std > 8 && stats.colours > 64 && stats.nonBackground > 0.05, '3D canvas is not blank (pixel variance, colours, non-background fraction)');
  const regionsDrawn = await page.evaluate(() => window.dexpbdReport.regionsDrawn ?? 0);
  check(regionsDrawn > 0, `constraint regions drawn in 3D: ${regionsDrawn}`);
  // Replays: the demonstration's always, the simulated run's when the work folder has one.
  const timelines = await page.evaluate(() => [...window.dexpbdReport.view3d.timelineSelect.options].map((o) => o.value));
  let hasRun = true;
  try { statSync(path.join(W, 'run')); } catch { hasRun = false; }
  check(timelines.includes('demo'), `the demonstration replay is offered (${timelines.join(', ')})`);
  check(timelines.includes('run') === hasRun, `the simulated-run replay is offered exactly when run/ exists (${hasRun})`);
  for (const tl of timelines) {
    await page.evaluate((v) => {
      const sel = window.dexpbdReport.view3d.timelineSelect;
      sel.value = v;
      sel.dispatchEvent(new Event('change'));
      window.dexpbdReport.view3d.setTime(0);
    }, tl);
    await page.waitForTimeout(300);
    const a = await canvas.screenshot({ path: path.join(args.screenshots, `4_view3d_${tl}_start.png`) });
    await page.evaluate(() => window.dexpbdReport.view3d.setTime(1e9));
    await page.waitForTimeout(300);
    const b = await canvas.screenshot({ path: path.join(args.screenshots, `4_view3d_${tl}_end.png`) });
    const diff = await pixelDifference(page, a, b);
    // A still scene renders identically (0 changed pixels); the moving spoon and fingertip
    // points change a few hundred pixels at least, even when the robot widens the view.
    check(diff > 0.0002, `the ${tl} replay moves the scene (${(100 * diff).toFixed(2)} % of the pixels change from start to end)`);
  }
  // Play for a moment through the button.
  await page.locator('#view3d button').first().click();
  await page.waitForTimeout(800);
  await page.locator('#view3d button').first().click();
  check(problems.length === 0, `no console/page errors or network requests in the full report${problems.length ? `: ${problems.join(' | ')}` : ''}`);
  await page.close();

  // ---- the empty folder's report: every section says "not run", no error
  const e = await openReport(path.join(empty, 'report.html'), 'empty');
  const emptyState = await e.page.evaluate(() => ({
    sections: window.dexpbdReport.sections,
    notRun: [...document.querySelectorAll('section')].map((s) => [s.id, s.querySelectorAll('.notrun-box').length]),
    badges: [...document.querySelectorAll('#summary .badge')].map((b) => b.textContent),
  }));
  check(Object.values(emptyState.sections).every((s) => s === 'ok'), 'empty folder: every section rendered');
  check(emptyState.notRun.filter(([id]) => id !== 'summary').every(([, n]) => n > 0), `empty folder: sections 2-6 say "not run" (${JSON.stringify(emptyState.notRun)})`);
  check(emptyState.badges.length > 0 && emptyState.badges.every((b) => b === 'not run'), 'empty folder: every stage in the summary is "not run"');
  await e.page.locator('main').screenshot({ path: path.join(args.screenshots, '0_empty_workdir.png') });
  check(e.problems.length === 0, `no console/page errors in the empty report${e.problems.length ? `: ${e.problems.join(' | ')}` : ''}`);
  await e.page.close();
} finally {
  await browser.close();
}

console.log(`screenshots in ${args.screenshots}`);
if (failures.length) {
  console.error(`${failures.length} check(s) failed:\n  ${failures.join('\n  ')}`);
  process.exit(1);
}
console.log('all checks passed');
