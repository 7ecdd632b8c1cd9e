// depthnav view: the navmesh, its search graph, the depth points and paths, in three.js (r111).
// Served by ViewServer (paths from the server's /path, updates from /events) or inlined into one
// file by `depthnav view --html` (window.DEPTHNAV_EMBEDDED; paths computed here, the same A* +
// funnel + line-of-sight shortcuts as src/path/). Tests read window.depthnavView.
(function () {
  'use strict';

  // ---- small vector helpers (arrays [x, y, z]) ----
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => Math.sqrt(dot(a, a));
  const normalize = (a) => { const n = norm(a); return n > 0 ? mul(a, 1 / n) : [0, 0, 0]; };
  const sq = (a) => dot(a, a);

  // Eigen's unitOrthogonal (float precision), so that the page's plane axes are the library's.
  function unitOrthogonal(v) {
    const prec = 1e-5;
    if (!(Math.abs(v[0]) <= Math.abs(v[2]) * prec) || !(Math.abs(v[1]) <= Math.abs(v[2]) * prec)) {
      const inv = 1 / Math.hypot(v[0], v[1]);
      return [-v[1] * inv, v[0] * inv, 0];
    }
    const inv = 1 / Math.hypot(v[1], v[2]);
    return [0, -v[2] * inv, v[1] * inv];
  }

  // ---- path queries: a port of src/path/locate.cpp and src/path/astar.cpp ----
  function buildIndex(nav) {
    const V = nav.vertices;
    const P = nav.polygons.map((p) => ({
      vs: p.vertices, n: normalize(p.normal), comp: p.component, walk: p.walkable,
      area: p.area || 0, nb: p.neighbors.slice().sort((a, b) => a - b),
    }));
    const nv = V.length;
    const key = (a, b) => a * nv + b;
    // Portals from the shared edges of listed neighbours (detail::link_shared_edges).
    const owner = new Map();
    P.forEach((p, pi) => {
      const k = p.vs.length;
      for (let i = 0; i < k; ++i) owner.set(key(p.vs[i], p.vs[(i + 1) % k]), pi);
    });
    const connected = (p, q) => P[p].nb.includes(q);
    const portals = [];
    P.forEach((p, pi) => {
      const vs = p.vs, k = vs.length;
      const across = new Array(k).fill(-1);
      for (let i = 0; i < k; ++i) {
        if (owner.get(key(vs[i], vs[(i + 1) % k])) !== pi) continue;
        const q = owner.get(key(vs[(i + 1) % k], vs[i]));
        if (q !== undefined && q !== pi && connected(pi, q)) across[i] = q;
      }
      for (let i = 0; i < k; ++i) {
        const q = across[i];
        if (q <= pi || across[(i + k - 1) % k] === q) continue;
        let e = i;
        while (across[(e + 1) % k] === q && (e + 1) % k !== i) e = (e + 1) % k;
        portals.push({ a: pi, b: q, va: vs[i], vb: vs[(e + 1) % k] });
      }
    });
    const portalsOf = P.map(() => []);
    portals.forEach((pt, i) => { portalsOf[pt.a].push(i); portalsOf[pt.b].push(i); });
    const up = Array.isArray(nav.up) && norm(nav.up) > 0 ? normalize(nav.up) : null;
    let axis = up;
    if (!axis) {
      axis = [0, 0, 0];
      P.forEach((p) => { if (p.walk) axis = add(axis, mul(p.n, p.area)); });
      axis = norm(axis) > 0 ? normalize(axis) : [0, 0, 1];
    }
    const ax = unitOrthogonal(axis), ay = cross(axis, ax);
    const flat = V.map((v) => [dot(v, ax), dot(v, ay)]);
    const boxes = P.map((p) => {
      let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
      p.vs.forEach((v) => {
        x0 = Math.min(x0, flat[v][0]); x1 = Math.max(x1, flat[v][0]);
        y0 = Math.min(y0, flat[v][1]); y1 = Math.max(y1, flat[v][1]);
      });
      return [x0, y0, x1, y1];
    });
    const walkable = [];
    P.forEach((p, i) => { if (p.walk) walkable.push(i); });
    return { V, P, portals, portalsOf, up, ax, ay, flat, boxes, walkable };
  }

  const flatOf = (ix, p) => [dot(p, ix.ax), dot(p, ix.ay)];

  function contains(ix, poly, pt, tol) {
    const vs = ix.P[poly].vs, n = vs.length;
    const px = pt[0], py = pt[1];
    let inside = false;
    for (let i = 0, j = n - 1; i < n; j = i++) {
      const a = ix.flat[vs[i]], b = ix.flat[vs[j]];
      if ((a[1] > py) !== (b[1] > py) && px < (b[0] - a[0]) * (py - a[1]) / (b[1] - a[1]) + a[0]) {
        inside = !inside;
      }
    }
    if (inside || tol <= 0) return inside;
    for (let i = 0, j = n - 1; i < n; j = i++) {
      const a = ix.flat[vs[i]], b = ix.flat[vs[j]];
      const e = [b[0] - a[0], b[1] - a[1]];
      const len2 = e[0] * e[0] + e[1] * e[1];
      let t = len2 > 0 ? ((pt[0] - a[0]) * e[0] + (pt[1] - a[1]) * e[1]) / len2 : 0;
      t = Math.min(1, Math.max(0, t));
      const dx = a[0] + t * e[0] - pt[0], dy = a[1] + t * e[1] - pt[1];
      if (dx * dx + dy * dy <= tol * tol) return true;
    }
    return false;
  }

  function closestOnPolygon(ix, poly, p) {
    const q = ix.P[poly], n = q.n, vs = q.vs;
    const v0 = ix.V[vs[0]];
    const onPlane = sub(p, mul(n, dot(n, sub(p, v0))));
    if (contains(ix, poly, flatOf(ix, onPlane), 0)) return onPlane;
    let best = ix.V[vs[0]], bestD = Infinity;
    for (let i = 0; i < vs.length; ++i) {
      const a = ix.V[vs[i]], b = ix.V[vs[(i + 1) % vs.length]];
      const ab = sub(b, a), len2 = sq(ab);
      const t = len2 > 0 ? Math.min(1, Math.max(0, dot(sub(p, a), ab) / len2)) : 0;
      const c = add(a, mul(ab, t));
      const d = sq(sub(c, p));
      if (d < bestD) { bestD = d; best = c; }
    }
    return best;
  }

  function overPolygon(ix, poly, p, vertical, edgeTol) {
    const q = ix.P[poly];
    const dir = ix.up || q.n;
    const facing = dot(dir, q.n);
    if (Math.abs(facing) <= 1e-3) return null;
    const v0 = ix.V[q.vs[0]];
    const height = dot(q.n, sub(v0, p)) / facing;
    const hit = add(p, mul(dir, height));
    if (Math.abs(height) <= vertical && contains(ix, poly, flatOf(ix, hit), Math.max(edgeTol, 1e-6))) {
      return { hit, height };
    }
    return null;
  }

  function findPolygon(ix, p, snap, allowSnap, edgeTol) {
    edgeTol = edgeTol || 0;
    const f = flatOf(ix, p);
    let best = -1, bestScore = Infinity, bestPoint = p;
    const margin = Math.max(edgeTol, 1e-6) + 1e-9;
    for (const poly of ix.walkable) {
      const b = ix.boxes[poly];
      if (f[0] < b[0] - margin || f[0] > b[2] + margin || f[1] < b[1] - margin || f[1] > b[3] + margin) continue;
      const o = overPolygon(ix, poly, p, 2 * snap, edgeTol);
      if (o && Math.abs(o.height) < bestScore) { bestScore = Math.abs(o.height); best = poly; bestPoint = o.hit; }
    }
    if (best < 0 && allowSnap) {
      for (const poly of ix.walkable) {
        const b = ix.boxes[poly];
        const dx = Math.max(b[0] - f[0], 0, f[0] - b[2]), dy = Math.max(b[1] - f[1], 0, f[1] - b[3]);
        if (dx * dx + dy * dy > snap * snap * 1.0001) continue;
        const c = closestOnPolygon(ix, poly, p);
        const d = norm(sub(c, p));
        if (d <= snap && d < bestScore) { bestScore = d; best = poly; bestPoint = c; }
      }
    }
    return { poly: best, point: bestPoint };
  }

  function lineOfSight(ix, poly, from, to) {
    const comp = ix.P[poly].comp;
    const d = sub(to, from);
    const samples = Math.max(1, Math.ceil(norm(d) / 0.0025));
    let last = poly;
    for (let k = 1; k < samples; ++k) {
      const p = add(from, mul(d, k / samples));
      if (overPolygon(ix, last, p, 0.1, 0.001)) continue;
      const found = findPolygon(ix, p, 0.05, false, 0.001).poly;
      if (found < 0 || ix.P[found].comp !== comp) return false;
      last = found;
    }
    return true;
  }

  function entryFraction(from, goal, a, b, ax, ay) {
    const fl = (p) => [dot(p, ax), dot(p, ay)];
    const cr = (u, v) => u[0] * v[1] - u[1] * v[0];
    const A = fl(a), P = fl(from), B = fl(b);
    const d = [B[0] - A[0], B[1] - A[1]];
    const len2 = d[0] * d[0] + d[1] * d[1];
    if (len2 < 1e-12) return 0.5;
    let G = fl(goal);
    const PA = [P[0] - A[0], P[1] - A[1]];
    const sp = cr(d, PA), sg = cr(d, [G[0] - A[0], G[1] - A[1]]);
    if (sp * sg > 0) { const s = 2 * sg / len2; G = [G[0] + s * d[1], G[1] - s * d[0]]; }
    const pg = [G[0] - P[0], G[1] - P[1]];
    const denom = cr(d, pg);
    const t = Math.abs(denom) > 1e-12 ? cr(PA, pg) / denom : (PA[0] * d[0] + PA[1] * d[1]) / len2;
    return Math.min(1, Math.max(0, t));
  }

  function stringPull(start, goal, portals, ax, ay) {
    const fl = (p) => [dot(p, ax), dot(p, ay)];
    const area = (a, b, c) => (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    const all = [[start, start]].concat(portals, [[goal, goal]]);
    const out = [start];
    let apex = start, left = start, right = start, apexI = 0, leftI = 0, rightI = 0;
    for (let i = 1; i < all.length; ++i) {
      const l = all[i][0], r = all[i][1];
      const A = fl(apex);
      if (area(A, fl(right), fl(r)) >= 0) {
        if (sq(sub(apex, right)) < 1e-14 || area(A, fl(left), fl(r)) < 0) {
          right = r; rightI = i;
        } else {
          out.push(left);
          apex = left; apexI = leftI;
          left = right = apex; leftI = rightI = apexI;
          i = apexI;
          continue;
        }
      }
      if (area(A, fl(left), fl(l)) <= 0) {
        if (sq(sub(apex, left)) < 1e-14 || area(A, fl(right), fl(l)) > 0) {
          left = l; leftI = i;
        } else {
          out.push(right);
          apex = right; apexI = rightI;
          left = right = apex; leftI = rightI = apexI;
          i = apexI;
          continue;
        }
      }
    }
    if (sq(sub(out[out.length - 1], goal)) > 0) out.push(goal);
    return out;
  }

  // A binary heap of [f, node], smallest f first, then smallest node (as the library's queue).
  function Heap() { this.a = []; }
  Heap.prototype.less = function (x, y) { return x[0] < y[0] || (x[0] === y[0] && x[1] < y[1]); };
  Heap.prototype.push = function (e) {
    const a = this.a; a.push(e);
    for (let i = a.length - 1; i > 0;) {
      const p = (i - 1) >> 1;
      if (!this.less(a[i], a[p])) break;
      [a[i], a[p]] = [a[p], a[i]]; i = p;
    }
  };
  Heap.prototype.pop = function () {
    const a = this.a, top = a[0], last = a.pop();
    if (a.length) {
      a[0] = last;
      for (let i = 0; ;) {
        const l = 2 * i + 1, r = l + 1;
        let m = i;
        if (l < a.length && this.less(a[l], a[m])) m = l;
        if (r < a.length && this.less(a[r], a[m])) m = r;
        if (m === i) break;
        [a[i], a[m]] = [a[m], a[i]]; i = m;
      }
    }
    return top;
  };

  function fmtG(v) { return String(Number(v.toPrecision(6))); }

  function findPath(ix, from, to, snap) {
    if (snap === undefined) snap = 0.25;
    const locate = (p, what) => {
      const r = findPolygon(ix, p, snap, true, 0);
      if (r.poly < 0) {
        throw new Error(what + ': point (' + p.map(fmtG).join(', ') + ') is farther than --snap ' +
                        fmtG(snap) + ' m from the navmesh');
      }
      return r;
    };
    const t0 = performance.now();
    const S = locate(from, '--from'), E = locate(to, '--to');
    const s = S.poly, e = E.poly, start = S.point, goal = E.point;
    const n = ix.P.length;
    const g = new Float64Array(n).fill(Infinity), parent = new Int32Array(n).fill(-1);
    const via = new Int32Array(n).fill(-1), closed = new Uint8Array(n), pos = new Array(n);
    const out = { found: false, length: 0, points: [], polygons: [], expanded: 0 };
    const open = new Heap();
    g[s] = 0; pos[s] = start;
    open.push([norm(sub(goal, start)), s]);
    let reached = false;
    while (open.a.length) {
      const p = open.pop()[1];
      if (closed[p]) continue;
      closed[p] = 1;
      ++out.expanded;
      if (p === e) { reached = true; break; }
      for (const k of ix.portalsOf[p]) {
        const portal = ix.portals[k];
        const q = portal.a === p ? portal.b : portal.a;
        if (!ix.P[q].walk || closed[q]) continue;
        const va = ix.V[portal.va], vb = ix.V[portal.vb];
        const mid = add(va, mul(sub(vb, va), entryFraction(pos[p], goal, va, vb, ix.ax, ix.ay)));
        let gq = g[p] + norm(sub(mid, pos[p]));
        if (q === e) gq += norm(sub(goal, mid));
        if (gq < g[q]) {
          g[q] = gq; parent[q] = p; via[q] = k; pos[q] = mid;
          open.push([q === e ? gq : gq + norm(sub(goal, mid)), q]);
        }
      }
    }
    if (reached) {
      out.found = true;
      for (let p = e; p >= 0; p = parent[p]) out.polygons.push(p);
      out.polygons.reverse();
      const portals = [];
      for (let i = 1; i < out.polygons.length; ++i) {
        const portal = ix.portals[via[out.polygons[i]]];
        const va = ix.V[portal.va], vb = ix.V[portal.vb];
        portals.push(portal.a === out.polygons[i - 1] ? [vb, va] : [va, vb]);
      }
      let ax = ix.ax, ay = ix.ay;
      if (!ix.up) { const nn = ix.P[s].n; ax = unitOrthogonal(nn); ay = cross(nn, ax); }
      const pulled = stringPull(start, goal, portals, ax, ay);
      out.points.push(pulled[0]);
      const last = pulled.length - 1;
      for (let i = 0; i < last;) {
        let j = last;
        if (j > i + 1 && !lineOfSight(ix, s, pulled[i], pulled[j])) {
          let lo = i + 1, hi = j;
          while (hi - lo > 1) {
            const m = (lo + hi) >> 1;
            if (lineOfSight(ix, s, pulled[i], pulled[m])) lo = m; else hi = m;
          }
          j = lo;
        }
        out.points.push(pulled[j]);
        i = j;
      }
      for (let i = 1; i < out.points.length; ++i) out.length += norm(sub(out.points[i], out.points[i - 1]));
    }
    out.micros = (performance.now() - t0) * 1000;
    out.graph = 'polygons';
    return out;
  }

  // ---- the page ----
  const embedded = window.DEPTHNAV_EMBEDDED || null;
  const V = window.depthnavView = {
    ready: false, error: null, mode: embedded ? 'file' : 'server', version: 0, loads: 0,
    navmesh: null, index: null, pointCount: 0,
    state: { picks: 0, from: null, to: null, fromText: null, toText: null, pending: false,
             done: false, found: null, length: null, error: null, points: null, queries: 0 },
    findPath: (from, to, snap) => findPath(V.index, from, to, snap),
  };
  const $ = (id) => document.getElementById(id);
  const status = (text) => { $('status').textContent = text; };

  // A disjoint mesh's colour: src/io/mesh_colour.hpp's hue, brightened to 0.25..0.95.
  function meshHue(c) {
    const h = ((c * 0.618033988749895) % 1.0) * 6.0;
    const x = 1.0 - Math.abs((h % 2.0) - 1.0);
    const t = [[1, x, 0], [x, 1, 0], [0, 1, x], [0, x, 1], [x, 0, 1], [1, 0, x]];
    return t[Math.min(5, Math.floor(h))];
  }
  V.componentColor = (c) => meshHue(c).map((v) => Math.round((0.25 + 0.7 * v) * 255));
  const GREY = [0.55, 0.55, 0.55];

  if (typeof THREE === 'undefined' || !THREE.OrbitControls) {
    V.error = 'three.js did not load';
    status(V.error);
    return;
  }
  const container = $('view');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  } catch (err) {
    V.error = 'WebGL is not available: ' + err.message;
    status(V.error);
    return;
  }
  renderer.setPixelRatio(1);
  renderer.setClearColor(0x1d1f24);
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, 1, 0.01, 1000);
  let controls = null;
  const groups = { mesh: new THREE.Group(), grey: new THREE.Group(), graph: new THREE.Group(),
                   points: new THREE.Group(), path: new THREE.Group() };
  Object.values(groups).forEach((g) => scene.add(g));
  groups.graph.visible = false;
  let pickables = [];
  let radius = 1, lift = [0, 0, 0.003], sensor = null;

  function render() { renderer.render(scene, camera); }
  V.render = render;
  function resize() {
    const w = Math.max(1, container.clientWidth), h = Math.max(1, container.clientHeight);
    renderer.setSize(w, h);
    camera.aspect = w / h;
    // The depth camera's whole frame fits: its horizontal field of view too on narrow windows.
    if (sensor) {
      const v = Math.max(sensor.vfov, 2 * Math.atan(Math.tan(sensor.hfov / 2) / camera.aspect));
      camera.fov = v * 180 / Math.PI;
    }
    camera.updateProjectionMatrix();
    render();
  }
  window.addEventListener('resize', resize);

  V.camera = camera;
  V.controls = () => controls;
  V.cameraMatrices = () => {
    camera.updateMatrixWorld();
    const rect = renderer.domElement.getBoundingClientRect();
    return { projection: camera.projectionMatrix.elements.slice(),
             view: camera.matrixWorldInverse.elements.slice(),
             left: rect.left, top: rect.top, width: rect.width, height: rect.height };
  };

  function clear(group) {
    while (group.children.length) {
      const o = group.children.pop();
      if (o.geometry) o.geometry.dispose();
      if (o.material) o.material.dispose();
    }
  }

  function buildScene(nav, points) {
    ['mesh', 'grey', 'graph', 'points', 'path'].forEach((k) => clear(groups[k]));
    const verts = nav.vertices;
    const up = Array.isArray(nav.up) ? normalize(nav.up) : null;
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    verts.forEach((v) => { lo = lo.map((x, i) => Math.min(x, v[i])); hi = hi.map((x, i) => Math.max(x, v[i])); });
    if (!verts.length) { lo = [-1, -1, -1]; hi = [1, 1, 1]; }
    radius = Math.max(0.05, norm(sub(hi, lo)) / 2);
    const fill = { walk: { pos: [], col: [] }, grey: { pos: [], col: [] } };
    const edges = [];
    nav.polygons.forEach((p) => {
      const t = p.walkable ? fill.walk : fill.grey;
      const c = p.walkable ? meshHue(p.component).map((v) => 0.25 + 0.7 * v) : GREY;
      const vs = p.vertices;
      for (let i = 1; i + 1 < vs.length; ++i) {
        [vs[0], vs[i], vs[i + 1]].forEach((v) => { t.pos.push(...verts[v]); t.col.push(...c); });
      }
      for (let i = 0; i < vs.length; ++i) edges.push(...verts[vs[i]], ...verts[vs[(i + 1) % vs.length]]);
    });
    const mk = (t, opts) => {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(t.pos, 3));
      g.setAttribute('color', new THREE.Float32BufferAttribute(t.col, 3));
      return new THREE.Mesh(g, new THREE.MeshBasicMaterial(Object.assign({
        vertexColors: THREE.VertexColors, side: THREE.DoubleSide,
        polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 }, opts)));
    };
    const walkMesh = mk(fill.walk, {});
    const greyMesh = mk(fill.grey, { transparent: true, opacity: 0.35, depthWrite: false });
    groups.mesh.add(walkMesh);
    groups.grey.add(greyMesh);
    pickables = [walkMesh, greyMesh];
    const eg = new THREE.BufferGeometry();
    eg.setAttribute('position', new THREE.Float32BufferAttribute(edges, 3));
    groups.mesh.add(new THREE.LineSegments(eg, new THREE.LineBasicMaterial({ color: 0x15171a })));
    // The search graph: nodes at the shared-edge midpoints, edges between nodes of one polygon.
    lift = mul(up || [0, 0, 0], radius * 0.004);
    const nodes = (nav.graph && nav.graph.nodes) || [];
    const np = [], ep = [];
    let graphEdges = 0;
    nodes.forEach((nd) => np.push(...add(nd.position, lift)));
    ((nav.graph && nav.graph.adjacency) || []).forEach((list, i) => list.forEach((j) => {
      if (j > i && j < nodes.length) { ep.push(...add(nodes[i].position, lift), ...add(nodes[j].position, lift)); ++graphEdges; }
    }));
    const ng = new THREE.BufferGeometry();
    ng.setAttribute('position', new THREE.Float32BufferAttribute(np, 3));
    groups.graph.add(new THREE.Points(ng, new THREE.PointsMaterial({ color: 0xffffff, size: 5, sizeAttenuation: false })));
    const gg = new THREE.BufferGeometry();
    gg.setAttribute('position', new THREE.Float32BufferAttribute(ep, 3));
    groups.graph.add(new THREE.LineSegments(gg, new THREE.LineBasicMaterial({ color: 0xf0f0f0, transparent: true, opacity: 0.7 })));
    // The depth frame's points, shaded by height along up.
    V.pointCount = points ? points.length / 3 : 0;
    if (V.pointCount > 0) {
      const pc = [];
      const axis = up || [0, -1, 0];
      let h0 = Infinity, h1 = -Infinity;
      for (let i = 0; i < points.length; i += 3) { const h = dot(points.slice(i, i + 3), axis); h0 = Math.min(h0, h); h1 = Math.max(h1, h); }
      for (let i = 0; i < points.length; i += 3) {
        const t = h1 > h0 ? (dot(points.slice(i, i + 3), axis) - h0) / (h1 - h0) : 0.5;
        pc.push(0.35 + 0.5 * t, 0.4 + 0.4 * t, 0.55 + 0.3 * (1 - t));
      }
      const pg = new THREE.BufferGeometry();
      pg.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
      pg.setAttribute('color', new THREE.Float32BufferAttribute(pc, 3));
      groups.points.add(new THREE.Points(pg, new THREE.PointsMaterial({ size: 2, sizeAttenuation: false, vertexColors: THREE.VertexColors })));
    }
    return { lo, hi, up, graphEdges };
  }

  // The first view is the depth camera's (params), turned so that up points up on screen.
  function placeCamera(nav, box) {
    const p = nav.params || {};
    const K = p.intrinsics, M = p.camera_to_world;
    const centre = mul(add(box.lo, box.hi), 0.5);
    let eye, fwd, down;
    if (K && K.fy > 0) {
      sensor = { vfov: 2 * Math.atan(K.height / 2 / K.fy), hfov: 2 * Math.atan(K.width / 2 / K.fx) };
      camera.fov = sensor.vfov * 180 / Math.PI;
      if (Array.isArray(M)) {
        eye = [M[0][3], M[1][3], M[2][3]]; fwd = [M[0][2], M[1][2], M[2][2]]; down = [M[0][1], M[1][1], M[2][1]];
      } else {
        eye = [0, 0, 0]; fwd = [0, 0, 1]; down = [0, 1, 0];
      }
    } else {
      camera.fov = 50;
      const u = box.up || [0, 1, 0];
      const side = unitOrthogonal(u);
      fwd = normalize(sub(mul(u, -0.8), side));
      eye = sub(centre, mul(fwd, radius * 2.2));
      down = mul(u, -1);
    }
    const upv = box.up || mul(down, -1);
    camera.up.set(upv[0], upv[1], upv[2]);
    camera.near = Math.max(0.005, radius * 0.002);
    camera.far = radius * 200 + 10;
    camera.position.set(eye[0], eye[1], eye[2]);
    const d = Math.max(dot(sub(centre, eye), fwd), radius * 0.1);
    const target = add(eye, mul(fwd, d));
    camera.lookAt(target[0], target[1], target[2]);
    camera.updateProjectionMatrix();
    if (controls) controls.dispose();
    controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.target.set(target[0], target[1], target[2]);
    controls.update();
    controls.addEventListener('change', render);
  }

  function heading(table, name) {
    const tr = document.createElement('tr'), th = document.createElement('th');
    th.colSpan = 2; th.textContent = name;
    tr.appendChild(th); table.appendChild(tr);
  }

  function row(table, name, value) {
    const tr = document.createElement('tr');
    const a = document.createElement('td'), b = document.createElement('td');
    a.textContent = name; b.textContent = value;
    tr.appendChild(a); tr.appendChild(b); table.appendChild(tr);
  }

  function fillPanel(nav, box) {
    const t = $('summary'), s = $('stages');
    t.textContent = ''; s.textContent = '';
    const walk = nav.polygons.filter((p) => p.walkable).length;
    const f3 = (v) => v.map((x) => x.toFixed(3)).join(', ');
    const params = nav.params || {};
    if (params.method) row(t, 'method', params.method);
    row(t, 'frame', nav.frame);
    row(t, 'up', Array.isArray(nav.up) ? f3(nav.up) : 'none');
    row(t, 'up source', nav.up_source + (nav.up_confidence !== undefined ? ' (' + Number(nav.up_confidence).toFixed(2) + ')' : ''));
    row(t, 'vertices', nav.vertices.length);
    row(t, 'polygons', nav.polygons.length + ' (' + walk + ' walkable)');
    row(t, 'disjoint meshes', nav.components);
    row(t, 'graph nodes', ((nav.graph && nav.graph.nodes) || []).length);
    row(t, 'graph edges', box.graphEdges);
    if (V.pointCount) row(t, 'depth points', V.pointCount);
    const stats = nav.stats || {};
    // One object of counts per stage that ran (older files: flat counts, shown as they are).
    const blocks = Object.keys(stats).filter((k) => k !== 'stage_ms' && stats[k] !== null && typeof stats[k] === 'object');
    Object.keys(stats).forEach((k) => {
      // The contract's convex_rejections stays at the top of every file; unify's block has it.
      if (blocks.length && k === 'convex_rejections') return;
      if (typeof stats[k] === 'number') row(t, k.replace(/_/g, ' '), stats[k]);
    });
    const c = $('counts');
    c.textContent = '';
    $('counts-title').hidden = !blocks.length;
    const count = (v) => Number.isInteger(v) ? v : Number(v).toPrecision(4);
    blocks.forEach((b) => {
      heading(c, b);
      Object.keys(stats[b]).forEach((k) => row(c, k.replace(/_/g, ' '), count(stats[b][k])));
    });
    const ms = stats.stage_ms || {};
    Object.keys(ms).forEach((k) => row(s, k, Number(ms[k]).toFixed(2)));
  }

  // ---- picking and paths ----
  const fmt = (v) => v.toFixed(5);
  const raycaster = new THREE.Raycaster();
  function pickAt(clientX, clientY) {
    const rect = renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2((clientX - rect.left) / rect.width * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    raycaster.setFromCamera(ndc, camera);
    const targets = pickables.filter((m) => m.parent && m.parent.visible);
    const hits = raycaster.intersectObjects(targets, false);
    if (!hits.length) return;
    pick([hits[0].point.x, hits[0].point.y, hits[0].point.z]);
  }

  const markerSize = () => Math.min(radius * 0.012, 0.012);
  function marker(p, colour) {
    const m = new THREE.Mesh(new THREE.SphereBufferGeometry(markerSize(), 12, 8),
                             new THREE.MeshBasicMaterial({ color: colour, depthTest: false }));
    m.position.set(p[0], p[1], p[2]);
    m.renderOrder = 10;
    groups.path.add(m);
  }

  function showPath(result) {
    const st = V.state;
    const info = $('path-info');
    info.classList.toggle('nopath', !result || !result.found);
    if (result && result.found) {
      // A tube along the path (lines are 1 px wide in WebGL), drawn over everything.
      const curve = new THREE.CurvePath();
      for (let i = 1; i < result.points.length; ++i) {
        const a = add(result.points[i - 1], lift), b = add(result.points[i], lift);
        curve.add(new THREE.LineCurve3(new THREE.Vector3(a[0], a[1], a[2]), new THREE.Vector3(b[0], b[1], b[2])));
      }
      if (curve.curves.length) {
        const tube = new THREE.Mesh(
          new THREE.TubeBufferGeometry(curve, 24 * curve.curves.length, markerSize() * 0.4, 6, false),
          new THREE.MeshBasicMaterial({ color: 0xffff40, depthTest: false }));
        tube.renderOrder = 9;
        groups.path.add(tube);
      }
      info.textContent = 'path ' + result.length.toFixed(4) + ' m\n' + result.points.length + ' points, ' +
                         result.polygons.length + ' polygons';
    } else {
      info.textContent = 'no path' + (st.error ? ': ' + st.error : ': start and goal are not connected');
    }
    render();
  }

  function pick(p) {
    const st = V.state;
    if (st.picks >= 2 || st.picks === 0) {
      clear(groups.path);
      Object.assign(st, { picks: 0, from: null, to: null, fromText: null, toText: null, done: false,
                          found: null, length: null, error: null, points: null });
    }
    const text = p.map(fmt).join(',');
    const parsed = text.split(',').map(Number);
    if (st.picks === 0) {
      st.from = parsed; st.fromText = text; st.picks = 1;
      marker(parsed, 0x40ff40);
      $('path-info').textContent = 'start ' + text + '\nclick the goal';
      $('path-info').classList.remove('nopath');
      render();
      return;
    }
    st.to = parsed; st.toText = text; st.picks = 2;
    marker(parsed, 0xff4040);
    query();
  }
  V.pick = pick;
  V.pickAt = pickAt;

  function finish(result, error, id) {
    const st = V.state;
    if (id !== st.queries) return;  // a newer query is on its way
    st.pending = false;
    st.error = error;
    st.found = result ? result.found : false;
    st.length = result && result.found ? result.length : null;
    st.points = result ? result.points : null;
    showPath(result);
    st.done = true;
  }

  function query() {
    const st = V.state;
    const id = ++st.queries;
    st.pending = true; st.done = false;
    if (V.mode === 'file') {
      let result = null, error = null;
      try { result = findPath(V.index, st.from, st.to, 0.25); } catch (err) { error = err.message; }
      finish(result, error, id);
      return;
    }
    fetch('path?from=' + encodeURIComponent(st.fromText) + '&to=' + encodeURIComponent(st.toText))
      .then((r) => r.json().then((j) => ({ ok: r.ok, j })))
      .then(({ ok, j }) => finish(ok ? j : null, ok ? null : (j.error || 'server error'), id))
      .catch((err) => finish(null, String(err), id));
  }

  let down = null;
  renderer.domElement.addEventListener('mousedown', (e) => { down = [e.clientX, e.clientY]; });
  renderer.domElement.addEventListener('click', (e) => {
    if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
    if (e.button === 0) pickAt(e.clientX, e.clientY);
  });
  $('path-clear').addEventListener('click', () => {
    clear(groups.path);
    Object.assign(V.state, { picks: 0, from: null, to: null, fromText: null, toText: null, done: false,
                             found: null, length: null, error: null, points: null });
    $('path-info').textContent = 'no points picked';
    $('path-info').classList.remove('nopath');
    render();
  });
  const toggle = (id, group) => {
    $(id).addEventListener('change', (e) => { groups[group].visible = e.target.checked; render(); });
    groups[group].visible = $(id).checked;
  };
  toggle('toggle-graph', 'graph');
  toggle('toggle-points', 'points');
  toggle('toggle-grey', 'grey');
  V.setGraph = (on) => { $('toggle-graph').checked = on; groups.graph.visible = on; render(); };

  // ---- loading ----
  function show(nav, points, version) {
    const first = !V.navmesh;
    V.navmesh = nav;
    V.index = buildIndex(nav);
    const box = buildScene(nav, points);
    if (first) placeCamera(nav, box);
    resize();
    fillPanel(nav, box);
    Object.assign(V.state, { picks: 0, from: null, to: null, fromText: null, toText: null, done: false,
                             found: null, length: null, error: null, points: null });
    $('path-info').textContent = 'no points picked';
    V.version = version;
    V.loads += 1;
    status((V.mode === 'file' ? 'offline file: paths computed in the page' : 'navmesh version ' + version) +
           ' | ' + nav.polygons.length + ' polygons');
    V.ready = true;
  }

  function fail(message) {
    V.error = message;
    status('error: ' + message);
  }

  if (embedded) {
    try { show(embedded.navmesh, embedded.points, 1); } catch (err) { fail(err.message); }
    return;
  }
  let loading = Promise.resolve();
  function load(version) {
    loading = loading.then(() => Promise.all([
      fetch('navmesh.json', { cache: 'no-store' }).then((r) => {
        if (!r.ok) throw new Error('navmesh.json: HTTP ' + r.status);
        return r.json().then((j) => ({ j, v: Number(r.headers.get('X-Depthnav-Version')) || version }));
      }),
      fetch('points.json', { cache: 'no-store' }).then((r) => (r.ok ? r.json() : [])),
    ]).then(([nav, points]) => { if (nav.v !== V.version) show(nav.j, points, nav.v); })
      .catch((err) => fail(err.message)));
  }
  const events = new EventSource('events');
  events.addEventListener('navmesh', (e) => { if (Number(e.data) !== V.version) load(Number(e.data)); });
  events.onerror = () => { if (V.ready) status('server gone: showing the last navmesh'); };
  V.events = events;
})();
