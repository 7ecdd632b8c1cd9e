// depthnav view in a real browser: Debian's headless Chromium driven by puppeteer-core.
//   node view.test.js CASE          CASE: pixels | path | nopath | html | live
//   node view.test.js screenshot NAVMESH.json DEPTH.png OUT.png    (docs/view.png)
// Environment: DEPTHNAV_CLI (the depthnav binary), CHROMIUM (default /usr/bin/chromium),
// DEPTHNAV_TEST_DIR (scratch folder), NODE_PATH (the node_modules with puppeteer-core).
'use strict';
const assert = require('assert');
const cp = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');
const zlib = require('zlib');

const CLI = process.env.DEPTHNAV_CLI || 'depthnav';
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const TIMEOUT = 30000;

let puppeteer;
try {
  puppeteer = require('puppeteer-core');
} catch (err) {
  console.error('view.test.js: puppeteer-core is not installed (npm ci in the build folder): ' + err.message);
  process.exit(2);
}
if (!fs.existsSync(CHROMIUM)) {
  console.error('view.test.js: ' + CHROMIUM + ': not found (apt-get install chromium; make deps does)');
  process.exit(2);
}

const cli = (args) => cp.execFileSync(CLI, args, { encoding: 'utf8' });

function scratch(name) {
  const base = process.env.DEPTHNAV_TEST_DIR || os.tmpdir();
  fs.mkdirSync(base, { recursive: true });
  return fs.mkdtempSync(path.join(base, name + '-'));
}

// The synth scene's navmesh in the world frame (its ground-truth pose): table or steps.
function navmesh(dir, scene) {
  const png = path.join(dir, scene + '.png'), gt = path.join(dir, scene + '_gt.json');
  const out = path.join(dir, scene + '.json');
  cli(['synth', scene, '-o', png, '--ground-truth', gt]);
  cli(['build', png, '--pose', gt, '-o', out, '-q']);
  return { json: out, png };
}

// `depthnav view ... --port 0`; resolves with the URL it prints.
function serve(args) {
  return new Promise((resolve, reject) => {
    const proc = cp.spawn(CLI, ['view', ...args, '--port', '0'], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '';
    const timer = setTimeout(() => reject(new Error('depthnav view printed no URL: ' + out + err)), TIMEOUT);
    proc.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) { clearTimeout(timer); resolve({ url: m[0], proc, stderr: () => err }); }
    });
    proc.stderr.on('data', (d) => { err += d; });
    proc.on('exit', (code) => { clearTimeout(timer); reject(new Error('depthnav view exited ' + code + ': ' + err)); });
  });
}

// SIGTERM ends the server cleanly (exit 0).
function stop(server) {
  return new Promise((resolve, reject) => {
    server.proc.removeAllListeners('exit');
    server.proc.on('exit', (code, signal) => {
      if (code === 0) resolve(); else reject(new Error('depthnav view ended with ' + (code === null ? signal : code)));
    });
    server.proc.kill('SIGTERM');
  });
}

async function browser() {
  return puppeteer.launch({
    executablePath: CHROMIUM,
    headless: true,
    protocolTimeout: 60000,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--disable-dev-shm-usage', '--no-first-run', '--allow-file-access-from-files'],
    defaultViewport: { width: 1200, height: 800, deviceScaleFactor: 1 },
  });
}

async function open(b, url) {
  const page = await b.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(url, { waitUntil: 'load', timeout: TIMEOUT });
  await page.waitForFunction('window.depthnavView && (window.depthnavView.ready || window.depthnavView.error)',
                             { timeout: TIMEOUT });
  const error = await page.evaluate(() => window.depthnavView.error);
  assert.strictEqual(error, null, 'page error: ' + error + ' ' + errors.join('; '));
  page.errors = errors;
  return page;
}

// Where the page's camera puts world point p, in page pixels (from its matrices).
function project(m, p) {
  const mul = (M, v) => [0, 1, 2, 3].map((r) => M[r] * v[0] + M[4 + r] * v[1] + M[8 + r] * v[2] + M[12 + r] * v[3]);
  const c = mul(m.projection, mul(m.view, [p[0], p[1], p[2], 1]));
  if (c[3] <= 0) return null;
  return [m.left + (c[0] / c[3] + 1) / 2 * m.width, m.top + (1 - c[1] / c[3]) / 2 * m.height];
}

// A minimal PNG reader (8-bit RGB/RGBA, as Chromium writes screenshots).
function readPng(buf) {
  let pos = 8, width = 0, height = 0, type = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos), kind = buf.toString('ascii', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (kind === 'IHDR') { width = data.readUInt32BE(0); height = data.readUInt32BE(4); type = data[9]; assert.strictEqual(data[8], 8); }
    if (kind === 'IDAT') idat.push(data);
    pos += 12 + len;
  }
  const ch = type === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * ch, out = Buffer.alloc(height * stride);
  for (let y = 0; y < height; ++y) {
    const f = raw[y * (stride + 1)];
    for (let x = 0; x < stride; ++x) {
      const v = raw[y * (stride + 1) + 1 + x];
      const a = x >= ch ? out[y * stride + x - ch] : 0;
      const b = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= ch && y > 0 ? out[(y - 1) * stride + x - ch] : 0;
      let p = 0;
      if (f === 1) p = a; else if (f === 2) p = b; else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) { const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c); p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      out[y * stride + x] = (v + p) & 255;
    }
  }
  return { width, height, at: (x, y) => [0, 1, 2].map((i) => out[(y * width + x) * ch + i]) };
}

// src/io/mesh_colour.hpp's hue at the page's brightness (0.25..0.95), 0..255.
function meshColour(c) {
  const h = ((c * 0.618033988749895) % 1.0) * 6.0;
  const x = 1.0 - Math.abs((h % 2.0) - 1.0);
  const t = [[1, x, 0], [x, 1, 0], [0, 1, x], [0, x, 1], [x, 0, 1], [1, 0, x]][Math.min(5, Math.floor(h))];
  return t.map((v) => Math.round((0.25 + 0.7 * v) * 255));
}

const centroid = (nav, p) => {
  const s = [0, 0, 0];
  p.vertices.forEach((v) => { for (let i = 0; i < 3; ++i) s[i] += nav.vertices[v][i] / p.vertices.length; });
  return s;
};

async function clickWorld(page, p) {
  const m = await page.evaluate(() => window.depthnavView.cameraMatrices());
  const s = project(m, p);
  assert(s && s[0] > m.left && s[0] < m.left + m.width && s[1] > m.top && s[1] < m.top + m.height,
         'point ' + p + ' is not on screen');
  await page.mouse.click(s[0], s[1]);
}

// Clicks start and goal; returns the page's state once its query is answered.
async function clickPath(page, a, b) {
  const before = await page.evaluate(() => window.depthnavView.state.queries);
  await clickWorld(page, a);
  await clickWorld(page, b);
  await page.waitForFunction((n) => window.depthnavView.state.queries > n && window.depthnavView.state.done,
                             { timeout: TIMEOUT }, before);
  const st = await page.evaluate(() => Object.assign({}, window.depthnavView.state));
  st.text = await page.$eval('#path-info', (e) => e.textContent);
  return st;
}

const cliPath = (json, from, to) => JSON.parse(cli(['path', json, '--from=' + from, '--to=' + to, '--json']));

// The table top round the box (README's worked example) and two unconnected surfaces.
const ROUND_THE_BOX = [[-0.05, 0.05, 0.61], [0.45, 0.05, 0.61]];
function unconnected(nav) {
  // The largest walkable polygon of the table top, and of the floor.
  const best = (test) => nav.polygons.filter((p) => p.walkable && test(centroid(nav, p)[2]))
    .sort((a, b) => b.area - a.area)[0];
  const top = best((z) => Math.abs(z - 0.61) < 0.02), floor = best((z) => Math.abs(z) < 0.02);
  assert(top && floor && top.component !== floor.component);
  return [centroid(nav, top), centroid(nav, floor)];
}

// The per-stage groups of the page's counts table, in order.
const stageGroups = (page) => page.$$eval('#counts th', (hs) => hs.map((h) => h.textContent));

const cases = {
  // Walkable pixels in the mesh colours where the polygons project.
  async pixels(b, dir) {
    const nm = navmesh(dir, 'table');
    const nav = JSON.parse(fs.readFileSync(nm.json, 'utf8'));
    const server = await serve([nm.json]);
    try {
      const page = await open(b, server.url);
      await page.evaluate(() => { window.depthnavView.setGraph(false); window.depthnavView.render(); });
      const shot = path.join(dir, 'pixels.png');
      await page.screenshot({ path: shot });
      const png = readPng(fs.readFileSync(shot));
      const m = await page.evaluate(() => window.depthnavView.cameraMatrices());
      let checked = 0, matched = 0;
      const components = new Set();
      for (const p of nav.polygons) {
        if (!p.walkable || p.area < 0.003) continue;
        const s = project(m, centroid(nav, p));
        if (!s || s[0] < m.left + 2 || s[1] < m.top + 2 || s[0] > m.left + m.width - 3 || s[1] > m.top + m.height - 3) continue;
        ++checked;
        const got = png.at(Math.round(s[0] - 0.5), Math.round(s[1] - 0.5));
        const want = meshColour(p.component);
        if (got.every((v, i) => Math.abs(v - want[i]) <= 8)) { ++matched; components.add(p.component); }
      }
      console.log('pixels: ' + matched + ' of ' + checked + ' walkable polygon centres in their mesh colour, ' +
                  components.size + ' meshes');
      assert(checked >= 8, 'too few polygons on screen: ' + checked);
      assert(matched >= 0.85 * checked, matched + ' of ' + checked);
      assert(components.size >= 2, 'floor and table top both seen');
      const panel = await page.$eval('#summary', (e) => e.textContent);
      assert(panel.includes('up source') && panel.includes('pose'), panel);
      assert.deepStrictEqual(await stageGroups(page), ['cells', 'planes', 'labels', 'polygons', 'partition']);
      assert.deepStrictEqual(page.errors, []);
    } finally { await stop(server); }
  },

  // Two clicks on the table top: the page's length is depthnav path's for the same points.
  async path(b, dir) {
    const nm = navmesh(dir, 'table');
    const server = await serve([nm.json]);
    try {
      const page = await open(b, server.url);
      const st = await clickPath(page, ...ROUND_THE_BOX);
      assert.strictEqual(st.error, null);
      assert.strictEqual(st.found, true, st.text);
      const want = cliPath(nm.json, st.fromText, st.toText);
      console.log('path: page ' + st.length + ' m, depthnav path ' + want.length + ' m (' + st.fromText + ' -> ' + st.toText + ')');
      assert.strictEqual(st.length, want.length);
      assert.deepStrictEqual(st.points, want.points);
      assert(st.text.includes('path ' + want.length.toFixed(4) + ' m'), st.text);
      assert(Math.abs(want.length - 0.66) < 0.03, 'round the box: ' + want.length);
      // The page's own A* + funnel (the --html file's) agrees with the server.
      const js = await page.evaluate((a, c) => window.depthnavView.findPath(a, c), st.from, st.to);
      assert(Math.abs(js.length - want.length) < 1e-3, 'in-page ' + js.length + ' vs ' + want.length);
      assert.deepStrictEqual(page.errors, []);
    } finally { await stop(server); }
  },

  // Table top and floor are not connected: "no path".
  async nopath(b, dir) {
    const nm = navmesh(dir, 'table');
    const nav = JSON.parse(fs.readFileSync(nm.json, 'utf8'));
    const server = await serve([nm.json]);
    try {
      const page = await open(b, server.url);
      const st = await clickPath(page, ...unconnected(nav));
      assert.strictEqual(st.found, false);
      assert(st.text.startsWith('no path'), st.text);
      assert.strictEqual(cliPath(nm.json, st.fromText, st.toText).found, false);
    } finally { await stop(server); }
  },

  // The --html file from file://: no server, the same lengths (within 1 mm).
  async html(b, dir) {
    const nm = navmesh(dir, 'table');
    const nav = JSON.parse(fs.readFileSync(nm.json, 'utf8'));
    const html = path.join(dir, 'view.html');
    cli(['view', nm.json, '--depth', nm.png, '--html', html]);
    const page = await open(b, 'file://' + html);
    assert.strictEqual(await page.evaluate(() => window.depthnavView.mode), 'file');
    assert(await page.evaluate(() => window.depthnavView.pointCount) > 10000);
    const st = await clickPath(page, ...ROUND_THE_BOX);
    assert.strictEqual(st.found, true, st.text);
    const want = cliPath(nm.json, st.fromText, st.toText);
    console.log('html: page ' + st.length + ' m, depthnav path ' + want.length + ' m');
    assert(Math.abs(st.length - want.length) < 1e-3, st.length + ' vs ' + want.length);
    const none = await clickPath(page, ...unconnected(nav));
    assert.strictEqual(none.found, false);
    assert(none.text.startsWith('no path'), none.text);
    // More pairs: polygon centres across the table top and the floor.
    const walk = nav.polygons.filter((p) => p.walkable && p.area > 0.002);
    let compared = 0, worst = 0;
    for (let i = 0; i < walk.length && compared < 24; i += 3) {
      const a = centroid(nav, walk[i]), c = centroid(nav, walk[(i * 7 + 5) % walk.length]);
      const fmt = (p) => p.map((v) => v.toFixed(5)).join(',');
      const want2 = cliPath(nm.json, fmt(a), fmt(c));
      const got = await page.evaluate((x, y) => window.depthnavView.findPath(x, y), fmt(a).split(',').map(Number), fmt(c).split(',').map(Number));
      assert.strictEqual(got.found, want2.found, fmt(a) + ' -> ' + fmt(c));
      if (got.found) worst = Math.max(worst, Math.abs(got.length - want2.length));
      ++compared;
    }
    console.log('html: ' + compared + ' more pairs, largest length difference ' + worst.toExponential(2) + ' m');
    assert(worst < 1e-3);
    assert.deepStrictEqual(page.errors, []);
  },

  // The counts panel groups the stages that ran, as the file names them; none of another method.
  async stats(b, dir) {
    const png = path.join(dir, 'table.png'), gt = path.join(dir, 'table_gt.json');
    cli(['synth', 'table', '-o', png, '--ground-truth', gt]);
    const want = {
      regions: [['--agent-radius', '0.05'], ['regions', 'agent', 'partition']],
      unify: [[], ['unify']],
    };
    for (const method of Object.keys(want)) {
      const json = path.join(dir, method + '.json'), html = path.join(dir, method + '.html');
      cli(['build', png, '--pose', gt, '--method', method, ...want[method][0], '-o', json, '-q']);
      cli(['view', json, '--html', html]);
      const stats = JSON.parse(fs.readFileSync(json, 'utf8')).stats;
      const page = await open(b, 'file://' + html);
      const groups = await stageGroups(page);
      console.log('stats: ' + method + ' shows ' + groups.join(', '));
      assert.deepStrictEqual(groups, want[method][1]);
      const counts = await page.$eval('#counts', (e) => e.textContent);
      const summary = await page.$eval('#summary', (e) => e.textContent);
      const stages = await page.$eval('#stages', (e) => e.textContent);
      if (method === 'unify') {
        assert(counts.includes('convex rejections' + stats.unify.convex_rejections), counts);
        assert(!stages.includes('cells') && stages.includes('connect'), stages);
      } else {
        assert(counts.includes('regions' + stats.regions.regions), counts);
        assert(stages.includes('agent') && !stages.includes('connect'), stages);
      }
      assert(!summary.includes('convex rejections') && !summary.includes('merges'), summary);
      assert(summary.includes('graph nodes') && summary.includes('valid pixels'), summary);
      assert.deepStrictEqual(page.errors, []);
      await page.close();
    }
  },

  // A new navmesh (depthnav view --watch, the file replaced) reaches the open page by SSE.
  async live(b, dir) {
    const table = navmesh(dir, 'table'), steps = navmesh(dir, 'steps');
    const shown = path.join(dir, 'shown.json');
    fs.copyFileSync(table.json, shown);
    const server = await serve([shown, '--watch']);
    try {
      const page = await open(b, server.url);
      const before = await page.evaluate(() => ({ v: window.depthnavView.version, n: window.depthnavView.navmesh.polygons.length }));
      const shot1 = await page.screenshot();
      fs.copyFileSync(steps.json, shown + '.tmp');
      fs.renameSync(shown + '.tmp', shown);
      await page.waitForFunction((v) => window.depthnavView.version > v && window.depthnavView.ready, { timeout: TIMEOUT }, before.v);
      const after = await page.evaluate(() => ({ v: window.depthnavView.version, n: window.depthnavView.navmesh.polygons.length }));
      const want = JSON.parse(fs.readFileSync(steps.json, 'utf8')).polygons.length;
      console.log('live: version ' + before.v + ' -> ' + after.v + ', polygons ' + before.n + ' -> ' + after.n);
      assert.strictEqual(after.n, want);
      const status = await page.$eval('#status', (e) => e.textContent);
      assert(status.includes('version ' + after.v), status);
      const shot2 = await page.screenshot();
      assert(!shot1.equals(shot2), 'the picture changed');
      assert.deepStrictEqual(page.errors, []);
    } finally { await stop(server); }
  },
};

// docs/view.png: the demo scene with its depth points, the graph and the path round the box.
async function screenshot(b, json, depth, out) {
  const server = await serve([json, '--depth', depth]);
  try {
    const page = await open(b, server.url);
    await page.evaluate(() => window.depthnavView.setGraph(true));
    const st = await clickPath(page, ...ROUND_THE_BOX);
    assert.strictEqual(st.found, true);
    // Orbit 25 degrees about up round the path's middle, to show the scene in 3D.
    await page.evaluate(() => {
      const V = window.depthnavView, cam = V.camera, c = V.controls(), st = V.state;
      const mid = new THREE.Vector3((st.from[0] + st.to[0]) / 2, (st.from[1] + st.to[1]) / 2, (st.from[2] + st.to[2]) / 2);
      const offset = cam.position.clone().sub(mid);
      offset.applyAxisAngle(cam.up, 25 * Math.PI / 180);
      offset.addScaledVector(cam.up, 0.15);
      cam.position.copy(mid).add(offset);
      c.target.copy(mid);
      c.update();
      V.render();
    });
    await page.screenshot({ path: out });
    console.log('wrote ' + out + ' (path ' + st.length.toFixed(4) + ' m)');
  } finally { await stop(server); }
}

(async () => {
  const name = process.argv[2];
  if (name !== 'screenshot' && !cases[name]) {
    console.error('usage: view.test.js ' + Object.keys(cases).join('|') + ' | screenshot NAVMESH DEPTH OUT.png');
    process.exit(2);
  }
  const t0 = Date.now();
  const b = await browser();
  let code = 0;
  try {
    if (name === 'screenshot') await screenshot(b, process.argv[3], process.argv[4], process.argv[5]);
    else await cases[name](b, scratch(name));
    console.log(name + ': ok (' + ((Date.now() - t0) / 1000).toFixed(1) + ' s)');
  } catch (err) {
    console.error(name + ': FAILED: ' + (err && err.stack ? err.stack : err));
    code = 1;
  } finally {
    await b.close();
  }
  process.exit(code);
})();
