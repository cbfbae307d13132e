/* airdrop studio: a small SVG map editor for cost-map scenarios (thesis Chapter 4).
 *
 * Geometry is kept as [lon, lat] (WGS84).  The screen shows a Web-Mercator projection scaled to
 * metres at the map origin ("world" units, y down), so an optional XYZ tile layer lines up.  The
 * world group carries one transform (pan/zoom); handles and drafts are drawn in screen pixels.
 */
"use strict";

const SVGNS = "http://www.w3.org/2000/svg";
const R_EARTH = 6378137.0;
const DEG = Math.PI / 180;
const LEVELS = ["high", "medium", "low", "exclusion", "constant", "region"];

const $ = (id) => document.getElementById(id);

const state = {
  config: null,         // GET /api/config
  base: null,           // the scenario dict being edited (sections the page does not touch stay)
  mapRef: null,         // costmap.map value ("builtin:kotka" or a path in the working folder)
  mapName: "",
  origin: [0, 0],       // [lat, lon]
  shapes: [],           // {level, coords: [[lon, lat], ...]}
  impact: null,         // [lon, lat]
  selected: null,       // index into shapes
  tool: "pan",
  draft: [],            // [lon, lat] corners of the polygon being drawn
  view: { cx: 0, cy: 0, s: 0.5 },
  mapBounds: null,      // world-unit bounds of the loaded map
  previewSeq: 0,
  previewTimer: null,
  roadLines: [],        // {highway, pts: [[u, v], ...]} in world units, for snapping
};

// Snap distance of the impact-point tool [screen pixels].
const SNAP_PX = 15;

// the nearest point of a selected road to world point (u, v), within SNAP_PX, else null
function snapToRoad(u, v) {
  const cm = state.base && state.base.costmap;
  const classes = cm && cm.roads && cm.roads.highways ? new Set(cm.roads.highways) : null;
  let best = null, bestD = SNAP_PX / state.view.s;
  for (const r of state.roadLines) {
    if (classes && !classes.has(r.highway)) continue;
    for (let k = 0; k + 1 < r.pts.length; k++) {
      const [a, b] = r.pts[k], [c, d] = r.pts[k + 1];
      const dx = c - a, dy = d - b, L = dx * dx + dy * dy;
      const t = L > 0 ? Math.max(0, Math.min(1, ((u - a) * dx + (v - b) * dy) / L)) : 0;
      const px = a + t * dx, py = b + t * dy, dist = Math.hypot(u - px, v - py);
      if (dist < bestD) { bestD = dist; best = [px, py]; }
    }
  }
  return best;
}

// ---------------------------------------------------------------- projection
let K = R_EARTH, M0 = 0, LON0 = 0;

function setOrigin(lat, lon) {
  state.origin = [lat, lon];
  K = R_EARTH * Math.cos(lat * DEG);
  LON0 = lon;
  M0 = Math.log(Math.tan(Math.PI / 4 + lat * DEG / 2));
}

function project(lon, lat) {
  return [K * (lon - LON0) * DEG, -K * (Math.log(Math.tan(Math.PI / 4 + lat * DEG / 2)) - M0)];
}

function unproject(u, v) {
  const lat = (2 * Math.atan(Math.exp(-v / K + M0)) - Math.PI / 2) / DEG;
  return [LON0 + u / (K * DEG), lat];
}

function svgSize() {
  const r = $("map").getBoundingClientRect();
  return [r.width || 800, r.height || 600];
}

function toScreen(u, v) {
  const [w, h] = svgSize();
  return [(u - state.view.cx) * state.view.s + w / 2, (v - state.view.cy) * state.view.s + h / 2];
}

function fromScreen(px, py) {
  const [w, h] = svgSize();
  return [(px - w / 2) / state.view.s + state.view.cx, (py - h / 2) / state.view.s + state.view.cy];
}

function eventLonLat(ev) {
  const r = $("map").getBoundingClientRect();
  const [u, v] = fromScreen(ev.clientX - r.left, ev.clientY - r.top);
  return unproject(u, v);
}

function el(tag, attrs, parent) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// ---------------------------------------------------------------- HTTP
async function api(method, url, body) {
  const opts = { method, headers: {} };
  if (method !== "GET") {   // state-changing requests carry this launch's token
    const meta = document.querySelector('meta[name="airdrop-token"]');
    opts.headers["X-Airdrop-Token"] = meta ? meta.content : "";
  }
  if (body instanceof Blob) opts.body = body;   // a file: sent as it is
  else if (body !== undefined) {
    opts.headers["Content-Type"] = "application/json";
    opts.body = JSON.stringify(body);
  }
  const r = await fetch(url, opts);
  let data = null;
  try { data = await r.json(); } catch (e) { data = null; }
  if (!r.ok) {
    const msg = data && data.detail ? data.detail : `HTTP ${r.status}`;
    throw new Error(typeof msg === "string" ? msg : JSON.stringify(msg));
  }
  return data;
}

function status(id, text, isError) {
  const e = $(id);
  e.textContent = text;
  e.classList.toggle("error", !!isError);
}

// ---------------------------------------------------------------- map layers
function roadClass(highway) {
  const h = String(highway || "");
  if (/^(motorway|trunk|primary)/.test(h)) return "road-major";
  if (/^(secondary|tertiary)/.test(h)) return "road-medium";
  if (/^(track|path|footway|cycleway|bridleway|steps|pedestrian)/.test(h)) return "road-track";
  return "road-minor";
}

function areaClass(p) {
  const v = [p.landuse, p.natural, p.leisure, p.kind, p.building ? "building" : ""]
    .filter(Boolean).join(" ");
  if (/building/.test(v)) return "area-building";
  if (/wood|forest|scrub/.test(v)) return "area-wood";
  if (/water|wetland|river|reservoir/.test(v)) return "area-water";
  if (/farm|meadow|orchard|allotment/.test(v)) return "area-farm";
  if (/grass|park|heath|pitch|garden/.test(v)) return "area-grass";
  if (/residential|industrial|commercial|retail|brownfield/.test(v)) return "area-urban";
  return "area-other";
}

function ringPath(ring) {
  let d = "";
  ring.forEach(([lon, lat], i) => {
    const [u, v] = project(lon, lat);
    d += (i ? "L" : "M") + u.toFixed(1) + " " + v.toFixed(1);
  });
  return d;
}

function drawMap(geojson) {
  const areas = $("layer-areas"), roads = $("layer-roads");
  areas.replaceChildren();
  roads.replaceChildren();
  state.roadLines = [];
  const areaD = {}, roadD = {};
  let minU = Infinity, minV = Infinity, maxU = -Infinity, maxV = -Infinity;
  const grow = (ring) => ring.forEach(([lon, lat]) => {
    const [u, v] = project(lon, lat);
    minU = Math.min(minU, u); maxU = Math.max(maxU, u);
    minV = Math.min(minV, v); maxV = Math.max(maxV, v);
  });
  for (const f of geojson.features || []) {
    const g = f.geometry, p = f.properties || {};
    if (!g) continue;
    if (g.type === "LineString" || g.type === "MultiLineString") {
      const lines = g.type === "LineString" ? [g.coordinates] : g.coordinates;
      const c = roadClass(p.highway);
      lines.forEach((l) => {
        roadD[c] = (roadD[c] || "") + ringPath(l); grow(l);
        state.roadLines.push({ highway: String(p.highway || "road"), pts: l.map(([lon, lat]) => project(lon, lat)) });
      });
    } else if (g.type === "Polygon" || g.type === "MultiPolygon") {
      const polys = g.type === "Polygon" ? [g.coordinates] : g.coordinates;
      const c = areaClass(p);
      polys.forEach((rings) => rings.forEach((r) => {
        areaD[c] = (areaD[c] || "") + ringPath(r) + "Z"; grow(r);
      }));
    }
  }
  const areaOrder = ["area-other", "area-urban", "area-farm", "area-grass", "area-wood",
                     "area-water", "area-building"];
  for (const c of areaOrder) {
    if (areaD[c]) el("path", { d: areaD[c], class: "area " + c, "fill-rule": "evenodd",
                               "data-layer": c }, areas);
  }
  if (roadD["road-minor"]) {
    el("path", { d: roadD["road-minor"], class: "road road-minor-casing",
                 "vector-effect": "non-scaling-stroke" }, roads);
  }
  for (const c of ["road-track", "road-minor", "road-medium", "road-major"]) {
    if (roadD[c]) el("path", { d: roadD[c], class: "road " + c, "data-layer": c,
                               "vector-effect": "non-scaling-stroke" }, roads);
  }
  state.mapBounds = isFinite(minU) ? [minU, minV, maxU, maxV] : [-1000, -1000, 1000, 1000];
}

function fitView() {
  const [a, b, c, d] = state.mapBounds || [-1000, -1000, 1000, 1000];
  const [w, h] = svgSize();
  state.view.cx = (a + c) / 2;
  state.view.cy = (b + d) / 2;
  state.view.s = 0.95 * Math.min(w / Math.max(c - a, 1), h / Math.max(d - b, 1));
  applyView();
}

function applyView() {
  const [w, h] = svgSize();
  const { cx, cy, s } = state.view;
  $("world").setAttribute("transform",
    `translate(${(w / 2 - cx * s).toFixed(3)} ${(h / 2 - cy * s).toFixed(3)}) scale(${s})`);
  drawScreen();
  drawTiles();
}

function zoomAt(px, py, factor) {
  const [u, v] = fromScreen(px, py);
  const s = Math.min(Math.max(state.view.s * factor, 1e-4), 200);
  const [w, h] = svgSize();
  state.view.s = s;
  state.view.cx = u - (px - w / 2) / s;
  state.view.cy = v - (py - h / 2) / s;
  applyView();
}

// XYZ tiles (only with `airdrop studio --tiles URL`)
function drawTiles() {
  const layer = $("layer-tiles");
  const tmpl = state.config && state.config.tiles;
  if (!tmpl) { layer.replaceChildren(); return; }
  const [w, h] = svgSize();
  const circ = 2 * Math.PI * K;                 // world units around the equator
  const z = Math.max(0, Math.min(19, Math.round(Math.log2(state.view.s * circ / 256))));
  const n = 2 ** z, tile = circ / n;            // world units per tile
  // world u of tile column 0 and v of tile row 0
  const u0 = -K * (LON0 + 180) * DEG, v0 = -K * (Math.PI - M0);
  const [ua, va] = fromScreen(0, 0), [ub, vb] = fromScreen(w, h);
  const i0 = Math.floor((ua - u0) / tile), i1 = Math.floor((ub - u0) / tile);
  const j0 = Math.max(0, Math.floor((va - v0) / tile)), j1 = Math.min(n - 1, Math.floor((vb - v0) / tile));
  if ((i1 - i0 + 1) * (j1 - j0 + 1) > 200) return;
  layer.replaceChildren();
  for (let i = i0; i <= i1; i++) {
    for (let j = j0; j <= j1; j++) {
      const x = ((i % n) + n) % n;
      const url = tmpl.replace("{z}", z).replace("{x}", x).replace("{y}", j)
        .replace("{s}", "abc"[(x + j) % 3]);
      el("image", { href: url, x: u0 + i * tile, y: v0 + j * tile, width: tile * 1.002,
                    height: tile * 1.002, preserveAspectRatio: "none" }, layer);
    }
  }
}

// ---------------------------------------------------------------- shapes
function drawShapes() {
  const g = $("layer-shapes");
  g.replaceChildren();
  state.shapes.forEach((s, i) => {
    const pts = s.coords.map(([lon, lat]) => project(lon, lat).map((t) => t.toFixed(2)).join(","));
    el("polygon", { points: pts.join(" "), class: `shape level-${s.level}` +
                    (state.selected === i ? " selected" : ""),
                    "data-index": i, "data-level": s.level,
                    "vector-effect": "non-scaling-stroke" }, g);
  });
  const list = $("shape-list");
  list.replaceChildren();
  state.shapes.forEach((s, i) => {
    const li = document.createElement("li");
    li.dataset.index = i;
    li.dataset.level = s.level;
    li.className = "shape-item" + (state.selected === i ? " selected" : "");
    const sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = getComputedStyle(g.children[i]).fill;
    li.append(sw, `${i + 1}. ${s.level} (${s.coords.length} corners)`);
    li.addEventListener("click", () => select(i));
    list.appendChild(li);
  });
  $("impact-text").textContent = state.impact
    ? `${state.impact[1].toFixed(5)} N, ${state.impact[0].toFixed(5)} E` : "none";
  drawScreen();
}

function drawScreen() {
  const g = $("screen");
  g.replaceChildren();
  if (state.selected !== null && state.shapes[state.selected]) {
    state.shapes[state.selected].coords.forEach(([lon, lat], k) => {
      const [x, y] = toScreen(...project(lon, lat));
      el("circle", { cx: x, cy: y, r: 6, class: "handle", "data-vertex": k }, g);
    });
  }
  if (state.draft.length) {
    const pts = state.draft.map(([lon, lat]) => toScreen(...project(lon, lat)).join(","));
    el("polyline", { points: pts.join(" "), class: "draft", id: "draft" }, g);
    pts.forEach((p, k) => {
      const [x, y] = p.split(",");
      el("circle", { cx: x, cy: y, r: k === 0 ? 6 : 4, class: "draft-vertex", "data-draft": k }, g);
    });
  }
  if (state.impact) {
    const [x, y] = toScreen(...project(...state.impact));
    el("circle", { cx: x, cy: y, r: 7, class: "impact", id: "impact-marker" }, g);
  }
}

function select(i) {
  state.selected = i;
  if (i !== null && state.shapes[i]) $("level").value = state.shapes[i].level;
  drawShapes();
}

function finishDraft() {
  // drop repeated corners (a double-click gives two clicks on the same spot)
  const pts = [];
  for (const p of state.draft) {
    const q = pts[pts.length - 1];
    if (!q || Math.hypot(...toScreen(...project(...p)).map((t, k) => t - toScreen(...project(...q))[k])) > 3) pts.push(p);
  }
  state.draft = [];
  if (pts.length < 3) { drawScreen(); status("preview-status", "a polygon needs at least 3 corners", true); return; }
  const level = $("level").value;
  if (level === "region") state.shapes = state.shapes.filter((s) => s.level !== "region");
  state.shapes.push({ level, coords: pts });
  state.selected = state.shapes.length - 1;
  drawShapes();
  schedulePreview();
}

function deleteSelected() {
  if (state.selected === null) return;
  state.shapes.splice(state.selected, 1);
  state.selected = null;
  drawShapes();
  schedulePreview();
}

function setTool(t) {
  state.tool = t;
  document.querySelectorAll(".tool").forEach((b) => b.classList.toggle("active", b.dataset.tool === t));
  $("map").setAttribute("class", "tool-" + t);
  if (t !== "draw" && state.draft.length) { state.draft = []; drawScreen(); }
}

// ---------------------------------------------------------------- pointer handling
function setupPointer() {
  const svg = $("map");
  let down = null;   // {x, y, cx, cy, moved, vertex}
  svg.addEventListener("pointerdown", (ev) => {
    if (ev.button !== 0) return;
    const vtx = ev.target.dataset ? ev.target.dataset.vertex : undefined;
    down = { x: ev.clientX, y: ev.clientY, cx: state.view.cx, cy: state.view.cy, moved: false,
             vertex: vtx === undefined ? null : Number(vtx), target: ev.target };
    svg.setPointerCapture(ev.pointerId);
  });
  svg.addEventListener("pointermove", (ev) => {
    const [lon, lat] = eventLonLat(ev);
    $("cursor-pos").textContent = `${lat.toFixed(5)} N ${lon.toFixed(5)} E`;
    if (!down) return;
    const dx = ev.clientX - down.x, dy = ev.clientY - down.y;
    if (!down.moved && Math.hypot(dx, dy) < 4) return;
    down.moved = true;
    if (down.vertex !== null) {
      state.shapes[state.selected].coords[down.vertex] = [lon, lat];
      drawShapes();
    } else {
      svg.classList.add("panning");
      state.view.cx = down.cx - dx / state.view.s;
      state.view.cy = down.cy - dy / state.view.s;
      applyView();
    }
  });
  svg.addEventListener("pointerup", (ev) => {
    if (!down) return;
    const d = down;
    down = null;
    svg.classList.remove("panning");
    if (d.moved) {
      if (d.vertex !== null) schedulePreview();
      return;
    }
    const ll = eventLonLat(ev);
    if (state.tool === "draw") {
      if (d.target.dataset && d.target.dataset.draft === "0" && state.draft.length >= 3) finishDraft();
      else { state.draft.push(ll); drawScreen(); }
    } else if (state.tool === "point") {
      const snapped = snapToRoad(...project(...ll));
      state.impact = snapped ? unproject(...snapped) : ll;
      drawShapes();
      schedulePreview();
    } else {
      const idx = d.target.dataset ? d.target.dataset.index : undefined;
      select(idx === undefined ? null : Number(idx));
    }
  });
  svg.addEventListener("dblclick", (ev) => {
    if (state.tool === "draw" && state.draft.length >= 3) { ev.preventDefault(); finishDraft(); }
  });
  svg.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    const r = svg.getBoundingClientRect();
    zoomAt(ev.clientX - r.left, ev.clientY - r.top, Math.exp(-ev.deltaY * 0.0015));
  }, { passive: false });
  document.addEventListener("keydown", (ev) => {
    if (["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement.tagName)) return;
    if (ev.key === "Enter" && state.draft.length) finishDraft();
    else if (ev.key === "Escape") { state.draft = []; drawScreen(); }
    else if (ev.key === "Delete" || ev.key === "Backspace") deleteSelected();
  });
}

// ---------------------------------------------------------------- spec <-> page
const PARAMS = ["alpha", "beta", "gamma", "delta"];

function costmapSpec() {
  const m = state.base.costmap ? JSON.parse(JSON.stringify(state.base.costmap)) : {};
  m.map = state.mapRef;
  m.origin = [state.origin[0], state.origin[1]];
  m.crs = "lonlat";
  m.mode = $("mode").value;
  m.shape = [Number($("grid-nx").value), Number($("grid-ny").value)];
  m.levels = { ...(m.levels || {}) };
  for (const lv of ["high", "medium", "low"]) m.levels[lv] = Number($("level-" + lv).value);
  const roads = { ...(m.roads || {}) };
  roads.all_roads_equal = $("all-roads-equal").checked;
  const boxes = [...document.querySelectorAll("#highway-list input")];
  if (boxes.length) {
    // the classes ticked here, plus the chosen classes this map does not have
    const shown = new Set(boxes.map((b) => b.dataset.highway));
    const kept = (roads.highways || []).filter((h) => !shown.has(h));
    roads.highways = [...kept, ...boxes.filter((b) => b.checked).map((b) => b.dataset.highway)];
  }
  for (const p of PARAMS) roads[p] = Number($(p).value);
  const polys = (lv) => state.shapes.filter((s) => s.level === lv).map((s) => ({ polygon: s.coords }));
  m.zones = state.shapes.filter((s) => ["high", "medium", "low"].includes(s.level))
    .map((s) => ({ level: s.level, polygon: s.coords }));
  m.exclusions = polys("exclusion");
  m.constant = polys("constant");
  const region = state.shapes.find((s) => s.level === "region");
  if (region) roads.region = region.coords; else delete roads.region;
  if (state.impact) roads.impact_point = state.impact; else delete roads.impact_point;
  m.roads = roads;
  return m;
}

function fromSpec(m) {
  state.mapRef = m.map || state.config.default_map;
  if (m.origin) setOrigin(m.origin[0], m.origin[1]);
  const roads = m.roads || {};
  $("mode").value = m.mode || "roads";
  $("all-roads-equal").checked = !!roads.all_roads_equal;
  for (const p of PARAMS) setParam(p, roads[p] === undefined ? 1.0 : roads[p]);
  const levels = { high: 0.99, medium: 0.66, low: 0.33, ...(m.levels || {}) };
  for (const lv of ["high", "medium", "low"]) $("level-" + lv).value = levels[lv];
  const shape = m.shape || [250, 250];
  $("grid-nx").value = shape[0];
  $("grid-ny").value = shape[1];
  state.shapes = [];
  for (const z of m.zones || []) state.shapes.push({ level: z.level, coords: z.polygon });
  for (const c of m.exclusions || []) state.shapes.push({ level: "exclusion", coords: c.polygon });
  for (const c of m.constant || []) state.shapes.push({ level: "constant", coords: c.polygon });
  if (roads.region) state.shapes.push({ level: "region", coords: roads.region });
  state.impact = roads.impact_point || null;
  state.selected = null;
}

function setParam(p, v) {
  $(p).value = v;
  $(p + "-range").value = v;
}

function scenarioDict() {
  const sc = JSON.parse(JSON.stringify(state.base));
  sc.costmap = costmapSpec();
  sc.site = { ...(sc.site || {}), latitude_deg: state.origin[0], longitude_deg: state.origin[1] };
  sc.montecarlo = { ...(sc.montecarlo || {}), runs: Number($("run-runs").value) };
  sc.planner = { ...(sc.planner || {}), samples: Number($("run-samples").value) };
  sc.wind = { ...(sc.wind || {}) };
  if ((sc.wind.kind || "constant") === "constant") {
    sc.wind.velocity_ms = [Number($("run-wind-n").value), Number($("run-wind-e").value), 0.0];
  }
  sc.release = { ...(sc.release || {}), altitude_m: Number($("run-altitude").value) };
  return sc;
}

function fromScenario(sc) {
  state.base = sc;
  fromSpec(sc.costmap || state.config.default_costmap);
  $("run-runs").value = sc.montecarlo.runs;
  $("run-samples").value = sc.planner.samples;
  const w = (sc.wind && sc.wind.velocity_ms) || [0, 0, 0];
  $("run-wind-n").value = w[0];
  $("run-wind-e").value = w[1];
  $("run-altitude").value = sc.release.altitude_m;
}

// ---------------------------------------------------------------- preview
function schedulePreview() {
  clearTimeout(state.previewTimer);
  state.previewTimer = setTimeout(preview, 250);
}

async function preview() {
  const seq = ++state.previewSeq;
  status("preview-status", "computing ...");
  const t0 = performance.now();
  try {
    const r = await api("POST", "/api/preview", costmapSpec());
    if (seq !== state.previewSeq) return;   // a newer request is on its way
    const img = $("preview-image");
    const [u0, v0] = project(r.bounds.west, r.bounds.north);
    const [u1, v1] = project(r.bounds.east, r.bounds.south);
    for (const e of [img, $("grid-outline")]) {
      e.setAttribute("x", u0); e.setAttribute("y", v0);
      e.setAttribute("width", u1 - u0); e.setAttribute("height", v1 - v0);
    }
    img.setAttribute("href", "data:image/png;base64," + r.png);
    img.dataset.hash = r.hash;
    status("preview-status", `${r.shape[0]} x ${r.shape[1]} cells, max ${r.max.toFixed(2)}; ` +
           `${r.seconds.toFixed(2)} s on the server, ${((performance.now() - t0) / 1000).toFixed(2)} s in all`);
  } catch (e) {
    if (seq === state.previewSeq) status("preview-status", e.message, true);
  }
}

// ---------------------------------------------------------------- files
async function uploadMap() {
  const f = $("map-file").files[0];
  if (!f) { status("map-status", "choose a file first", true); return; }
  const limit = state.config.max_upload_bytes;
  if (f.size > limit) {
    status("map-status", `map upload = ${f.size} bytes is not allowed: must be at most ${limit} bytes`, true);
    return;
  }
  status("map-status", "uploading ...");
  try {
    const r = await api("POST", "/api/map?name=" + encodeURIComponent(f.name), f);
    state.mapRef = r.map;
    showMap(r);
    status("map-status", `${r.features} features read`);
    schedulePreview();
  } catch (e) { status("map-status", e.message, true); }
}

function showMap(r, origin) {
  // the frame origin: a loaded scenario's own, else the map's centre
  const o = origin || r.origin;
  if (o) setOrigin(o[0], o[1]);
  state.mapName = r.name;
  $("map-name").textContent = r.name;
  showHighways(r.highways || []);
  drawMap(r.geojson);
  fitView();
  drawShapes();
}

function showHighways(classes) {
  const list = $("highway-list");
  list.replaceChildren();
  const cm = state.base && state.base.costmap;
  const chosen = new Set((cm && cm.roads && cm.roads.highways) || state.config.default_highways);
  for (const h of classes) {
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.dataset.highway = h;
    box.checked = chosen.has(h);
    box.addEventListener("change", () => {
      state.base.costmap = costmapSpec();  // keep the choice when the map is redrawn
      schedulePreview();
    });
    label.append(box, h);
    list.appendChild(label);
  }
}

async function loadMapRef(ref, origin) {
  const r = await api("GET", "/api/map?map=" + encodeURIComponent(ref));
  showMap(r, origin);
}

async function saveScenario() {
  try {
    const r = await api("POST", "/api/scenario/save", { path: $("scenario-path").value, scenario: scenarioDict() });
    status("file-status", `saved ${r.path}`);
  } catch (e) { status("file-status", e.message, true); }
}

async function loadScenario() {
  try {
    const r = await api("GET", "/api/scenario/load?path=" + encodeURIComponent($("scenario-path").value));
    fromScenario(r.scenario);
    const cm = r.scenario.costmap || {};
    await loadMapRef(state.mapRef, cm.origin);
    status("file-status", `loaded ${r.path}`);
    schedulePreview();
  } catch (e) { status("file-status", e.message, true); }
}

// ---------------------------------------------------------------- run
async function startRun() {
  $("metrics-table").replaceChildren();
  $("figures").replaceChildren();
  try {
    const r = await api("POST", "/api/run", { scenario: scenarioDict() });
    $("btn-run").disabled = true;
    status("run-stage", "started");
    pollRun(r.id);
  } catch (e) { status("run-stage", e.message, true); }
}

async function pollRun(id) {
  let r;
  try { r = await api("GET", "/api/run/" + id); } catch (e) {
    status("run-stage", e.message, true); $("btn-run").disabled = false; return;
  }
  $("run-progress").value = r.fraction;
  $("run-progress").dataset.state = r.state;
  if (r.state === "done") {
    status("run-stage", `done in ${r.seconds.toFixed(1)} s`);
    showResults(r);
    $("btn-run").disabled = false;
  } else if (r.state === "failed") {
    status("run-stage", r.error, true);
    $("btn-run").disabled = false;
  } else {
    status("run-stage", r.stage);
    setTimeout(() => pollRun(id), 500);
  }
}

const METRIC_ROWS = [["50 % CEP [m]", "cep50_m", 1], ["90 % CEP [m]", "cep90_m", 1],
  ["mean error north [m]", "mean_error_north_m", 1], ["mean error east [m]", "mean_error_east_m", 1],
  ["exclusion hits", "exclusion_hits", 0], ["median road distance [m]", "road_median_m", 1],
  ["mean cost-map value at impact", "mean_costmap_value", 3]];

function showResults(r) {
  const t = $("metrics-table");
  const names = Object.keys(r.metrics);
  const head = document.createElement("tr");
  head.append(...["metric", ...names].map((n) => { const th = document.createElement("th"); th.textContent = n; return th; }));
  t.appendChild(head);
  for (const [label, key, digits] of METRIC_ROWS) {
    if (!names.some((n) => r.metrics[n][key] !== undefined && r.metrics[n][key] !== null)) continue;
    const tr = document.createElement("tr");
    tr.dataset.metric = key;
    const cells = [label, ...names.map((n) => {
      const v = r.metrics[n][key];
      return v === undefined || v === null ? "" : Number(v).toFixed(digits);
    })];
    tr.append(...cells.map((c) => { const td = document.createElement("td"); td.textContent = c; return td; }));
    t.appendChild(tr);
  }
  for (const [name, url] of Object.entries(r.files)) {
    if (!url.endsWith(".png")) continue;
    const a = document.createElement("a");
    a.href = url; a.target = "_blank";
    const img = document.createElement("img");
    img.src = url; img.alt = name; img.dataset.figure = name;
    a.appendChild(img);
    $("figures").appendChild(a);
  }
}

// ---------------------------------------------------------------- start
function bindControls() {
  document.querySelectorAll(".tool").forEach((b) => b.addEventListener("click", () => setTool(b.dataset.tool)));
  $("btn-finish").addEventListener("click", finishDraft);
  $("btn-cancel").addEventListener("click", () => { state.draft = []; drawScreen(); });
  $("btn-delete").addEventListener("click", deleteSelected);
  $("level").addEventListener("change", () => {
    const s = state.shapes[state.selected];
    if (s && state.tool !== "draw") { s.level = $("level").value; drawShapes(); schedulePreview(); }
  });
  for (const p of PARAMS) {
    $(p + "-range").addEventListener("input", () => { $(p).value = $(p + "-range").value; schedulePreview(); });
    $(p).addEventListener("change", () => { $(p + "-range").value = $(p).value; schedulePreview(); });
  }
  for (const id of ["mode", "all-roads-equal", "grid-nx", "grid-ny", "level-high", "level-medium",
                    "level-low"]) {
    $(id).addEventListener("change", schedulePreview);
  }
  $("show-preview").addEventListener("change", () => {
    $("preview-image").style.display = $("show-preview").checked ? "" : "none";
  });
  $("preview-opacity").addEventListener("input", () => $("preview-image").setAttribute("opacity", $("preview-opacity").value));
  $("btn-upload").addEventListener("click", uploadMap);
  $("btn-save").addEventListener("click", saveScenario);
  $("btn-load").addEventListener("click", loadScenario);
  $("btn-run").addEventListener("click", startRun);
  const zoomCentre = (f) => { const [w, h] = svgSize(); zoomAt(w / 2, h / 2, f); };
  $("zoom-in").addEventListener("click", () => zoomCentre(1.5));
  $("zoom-out").addEventListener("click", () => zoomCentre(1 / 1.5));
  $("zoom-fit").addEventListener("click", fitView);
  window.addEventListener("resize", applyView);
}

async function start() {
  bindControls();
  setupPointer();
  state.config = await api("GET", "/api/config");
  fromScenario(state.config.default_scenario);
  try { await loadMapRef(state.mapRef, state.origin); } catch (e) { status("map-status", e.message, true); }
  document.body.dataset.ready = "1";
  schedulePreview();
}

start();
