/* airdrop studio: the page of `airdrop studio` (thesis Chapter 4's scenario creator).
 *
 * The map is Leaflet (static/vendor/leaflet), the drawing and editing tools are Leaflet-Geoman
 * (static/vendor/leaflet-geoman): polygons and rectangles, corner insert / move / delete, whole
 * shape drag, shapes that would cross themselves refused while they are drawn.  This file keeps
 * the scenario in step with what is on the map and talks to the studio's HTTP API
 * (src/airdrop/studio/app.py).  Geometry goes to the server as [lon, lat] (WGS84).
 */
"use strict";

const $ = (id) => document.getElementById(id);
const DEG = Math.PI / 180;

// Outline and fill of each drawn level: colour (thesis Fig. 4.2: red high, yellow medium,
// green low, black exclusion) and a dash pattern, so the levels differ in grey scale too.
const LEVEL_STYLE = {
  high: { color: "#a00000", fillColor: "#e02020", weight: 2.5, dashArray: null, fillOpacity: 0.2 },
  medium: { color: "#8a7400", fillColor: "#f0d020", weight: 2.5, dashArray: "10 5", fillOpacity: 0.2 },
  low: { color: "#107020", fillColor: "#30b040", weight: 2.5, dashArray: "2 5", fillOpacity: 0.2 },
  exclusion: { color: "#000000", fillColor: "#000000", weight: 3.5, dashArray: null, fillOpacity: 0.45 },
  constant: { color: "#c00040", fillColor: "#ff4080", weight: 2.5, dashArray: "14 4 2 4", fillOpacity: 0.2 },
  region: { color: "#10a060", fillColor: "#10a060", weight: 3, dashArray: "8 4", fillOpacity: 0.0 },
};
const LEVEL_LABEL = { high: "high", medium: "medium", low: "low", exclusion: "exclusion",
  constant: "constant probability", region: "road-network region" };
const SELECTED_STYLE = { color: "#2a6fdb", weight: 4 };

const ROAD_STYLE = {
  "road-major": { color: "#e08a3c", weight: 4 },
  "road-medium": { color: "#f2c14e", weight: 3 },
  "road-minor": { color: "#ffffff", weight: 2 },
  "road-track": { color: "#8a6d3b", weight: 1.2, dashArray: "4 3" },
};
const AREA_FILL = {
  "area-wood": "#b5d29a", "area-water": "#9cc6e8", "area-farm": "#eee3b8",
  "area-building": "#c9bfb3", "area-grass": "#cfe8b0", "area-urban": "#e3dcd5",
  "area-other": "#dedbd0",
};
const POLICY_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf"];
const RESULT_LABEL = { release_box: "release box", carp: "CARP", line_of_control: "line of control",
  aim_point: "aim point", impacts: "impacts", cep: "CEP circles (50 %, 90 %)",
  exclusion_hits: "exclusion hits" };
const RESULT_ORDER = Object.keys(RESULT_LABEL);

// Snap distance of the impact-point tool [screen pixels].
const SNAP_PX = 15;

const state = {
  config: null,        // GET /api/config
  base: null,          // the scenario dict being edited (tables the page does not touch stay)
  mapRef: null,        // costmap.map ("builtin:kotka" or a path in the working folder)
  origin: [0, 0],      // [lat, lon] of the frame origin
  impact: null,        // [lon, lat]
  impactMarker: null,
  selected: null,      // the selected shape layer
  tool: null,          // "point" while the impact-point tool is on
  history: [],         // snapshots before each change (undo)
  snapshot: null,      // the current snapshot
  restoring: false,
  dirty: false,        // changes since the last save or load
  previewSeq: 0,
  previewTimer: null,
  previewShown: null,  // the costmap spec (JSON) the shown preview was made from
  pixels: null,        // the preview's RGBA pixels for the value under the cursor
  overlay: null,
  gridOutline: null,
  mapLayers: [],
  roadLines: [],       // {highway, latlngs} for snapping
  runId: null,
  pollTimer: null,
  resultLayers: {},
  windFiles: [],
  token: "",
};

// ---------------------------------------------------------------- HTTP
class ApiError extends Error {
  constructor(status, data) {
    const detail = data && data.detail !== undefined ? data.detail : `HTTP ${status}`;
    super(typeof detail === "string" ? detail : JSON.stringify(detail));
    this.status = status;
    this.field = data && data.field ? String(data.field) : null;
    this.code = data && data.code ? String(data.code) : null;
  }
}

// Every state-changing request carries the page's token (the <meta name="airdrop-token"> the
// server put in index.html); JSON bodies say so in Content-Type.
async function api(method, url, body) {
  const opts = { method, headers: {} };
  if (method !== "GET" && method !== "HEAD") opts.headers["X-Airdrop-Token"] = state.token;
  if (body instanceof Blob) {
    opts.headers["Content-Type"] = "application/octet-stream";
    opts.body = body;
  } else if (body !== undefined) {
    opts.headers["Content-Type"] = "application/json";
    opts.body = JSON.stringify(body);
  } else if (method !== "GET") {
    opts.headers["Content-Type"] = "application/json";
    opts.body = "{}";
  }
  const r = await fetch(url, opts);
  let data = null;
  try { data = await r.json(); } catch (e) { data = null; }
  if (!r.ok) throw new ApiError(r.status, data);
  return data;
}

function status(id, text, isError) {
  const e = $(id);
  e.textContent = text;
  e.classList.toggle("error", !!isError);
}

// ---------------------------------------------------------------- errors next to their control
// The server names what caused an error (`field`: a scenario path or a request part); the page
// shows the message beside that control, with the control's own label.  Longest prefix wins.
const FIELD_CONTROLS = [
  ["save.path", "scenario-path", "Scenario path"],
  ["path", "scenario-path", "Scenario path"],
  ["wind.file", "wind-file", "Wind file"],
  ["wind.time", "wind-time", "Wind time"],
  ["wind upload", "wind-file", "Wind file"],
  ["wind.velocity_ms", "wind-speed", "Wind speed and direction"],
  ["wind", "wind-kind", "Wind"],
  ["release.altitude_m", "run-altitude", "Release altitude"],
  ["release", "run-altitude", "Release"],
  ["transition", "run-altitude", "Release altitude and parachute opening"],
  ["planner.z_max_m", "run-altitude", "Release altitude"],
  ["montecarlo.runs", "run-runs", "Runs per policy"],
  ["montecarlo", "run-runs", "Monte Carlo"],
  ["planner.samples", "run-samples", "Planner samples N"],
  ["planner", "run-samples", "Planner"],
  ["costmap.shape", "grid-nx", "Grid"],
  ["costmap.levels", "level-high", "Zone levels"],
  ["costmap.roads.alpha", "alpha", "α"],
  ["costmap.roads.beta", "beta", "β"],
  ["costmap.roads.gamma", "gamma", "γ"],
  ["costmap.roads.delta", "delta", "δ"],
  ["costmap.roads.impact_point", "tool-point", "Impact point"],
  ["costmap.roads.highways", "highway-list", "Roads counted"],
  ["costmap.roads.region", "shape-list", "Road-network region"],
  ["costmap.roads", "mode", "Road network"],
  ["costmap.zones", "shape-list", "Drawn zones"],
  ["costmap.exclusions", "shape-list", "Exclusion zones"],
  ["costmap.constant", "shape-list", "Constant-probability zones"],
  ["costmap.map", "map-file", "Map"],
  ["map upload", "map-file", "Map file"],
  ["costmap", "mode", "Cost map"],
  ["scenario.costmap", "mode", "Cost map"],
];

function controlFor(field) {
  if (!field) return null;
  let best = null;
  for (const row of FIELD_CONTROLS) {
    const [prefix] = row;
    if ((field === prefix || field.startsWith(prefix + ".") || field.startsWith(prefix + " ") ||
         field.startsWith(prefix + "[")) && (!best || prefix.length > best[0].length)) best = row;
  }
  return best;
}

// "wind.file = 'x' is not allowed: must ..." -> "Wind file: 'x' is not allowed: must ..."
function inPageWords(message, field, label) {
  let m = String(message);
  if (m.toLowerCase().startsWith(label.toLowerCase())) return m;   // the server's own words
  if (field && m.startsWith(field)) m = m.slice(field.length).replace(/^\s*[=:]\s*/, "");
  return `${label}: ${m}`;
}

function clearErrors() {
  document.querySelectorAll(".field-error").forEach((e) => e.remove());
  document.querySelectorAll(".invalid").forEach((e) => e.classList.remove("invalid"));
}

function showError(err, fallbackId) {
  const row = controlFor(err.field);
  const control = row && $(row[1]);
  if (!control) { status(fallbackId, err.message, true); return; }
  control.classList.add("invalid");
  const anchor = control.closest("label") || control;
  let box = anchor.nextElementSibling;
  if (!box || !box.classList.contains("field-error")) {
    box = document.createElement("div");
    box.className = "field-error";
    anchor.after(box);
  }
  box.dataset.field = err.field;
  box.dataset.for = row[1];
  box.textContent = inPageWords(err.message, err.field, row[2]);
  box.scrollIntoView({ block: "nearest" });
  status(fallbackId, `not done: see "${row[2]}"`, true);
}

// ---------------------------------------------------------------- the map
const map = L.map("map", { zoomSnap: 0.25, boxZoom: false });
map.attributionControl.setPrefix("Leaflet");
L.control.scale({ imperial: false, maxWidth: 160, position: "bottomleft" }).addTo(map);
for (const [name, z] of [["areas", 250], ["preview", 350], ["roads", 380], ["results", 450]]) {
  const p = map.createPane(name);
  p.style.zIndex = z;
  if (name !== "results") p.style.pointerEvents = "none";
}
const drawn = L.featureGroup().addTo(map);   // the drawn zones, exclusions, regions

map.pm.setGlobalOptions({
  allowSelfIntersection: false, finishOn: "dblclick", layerGroup: drawn, snappable: false,
  removeVertexOn: "contextmenu", templineStyle: { color: "#2a6fdb" },
  hintlineStyle: { color: "#2a6fdb", dashArray: "5 5" },
});
map.pm.addControls({
  position: "topleft", drawMarker: false, drawCircleMarker: false, drawPolyline: false,
  drawCircle: false, drawText: false, cutPolygon: false, rotateMode: false,
  drawPolygon: true, drawRectangle: true, editMode: true, dragMode: true, removalMode: true,
});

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

// The map's roads and areas (GET /api/map) as vector layers, under the preview and the shapes.
function drawMap(geojson) {
  state.mapLayers.forEach((l) => map.removeLayer(l));
  state.roadLines = [];
  const feats = geojson.features || [];
  const isLine = (f) => f.geometry && /LineString$/.test(f.geometry.type);
  const isArea = (f) => f.geometry && /Polygon$/.test(f.geometry.type);
  const areas = L.geoJSON({ type: "FeatureCollection", features: feats.filter(isArea) }, {
    pane: "areas", interactive: false, pmIgnore: true,
    style: (f) => {
      const c = areaClass(f.properties || {});
      return { stroke: false, fillColor: AREA_FILL[c], fillOpacity: state.config.tiles ? 0.35 : 1,
               className: `area ${c}` };
    },
  });
  const lines = feats.filter(isLine);
  const casing = L.geoJSON({ type: "FeatureCollection",
    features: lines.filter((f) => roadClass((f.properties || {}).highway) === "road-minor") }, {
    pane: "roads", interactive: false, pmIgnore: true,
    style: () => ({ color: "#999999", weight: 3.4, className: "road-casing" }),
  });
  const roads = L.geoJSON({ type: "FeatureCollection", features: lines }, {
    pane: "roads", interactive: false, pmIgnore: true,
    style: (f) => {
      const c = roadClass((f.properties || {}).highway);
      return { ...ROAD_STYLE[c], lineCap: "round", lineJoin: "round", className: `road ${c}` };
    },
    onEachFeature: (f, layer) => {
      const h = String((f.properties || {}).highway || "road");
      const parts = f.geometry.type === "LineString" ? [layer.getLatLngs()] : layer.getLatLngs();
      parts.forEach((ll) => state.roadLines.push({ highway: h, latlngs: ll }));
    },
  });
  state.mapLayers = [areas, casing, roads];
  state.mapLayers.forEach((l) => l.addTo(map));
  const b = L.featureGroup(state.mapLayers).getBounds();
  state.mapBounds = b.isValid() ? b : null;
}

function fitMap() {
  if (state.mapBounds) map.fitBounds(state.mapBounds, { padding: [10, 10] });
  else map.setView([state.origin[0], state.origin[1]], 14);
}

// the nearest point of a counted road to `latlng`, within SNAP_PX on the screen, else null
function snapToRoad(latlng) {
  const cm = state.base && state.base.costmap;
  const classes = cm && cm.roads && cm.roads.highways ? new Set(cm.roads.highways) : null;
  const p = map.latLngToLayerPoint(latlng);
  let best = null, bestD = SNAP_PX;
  for (const r of state.roadLines) {
    if (classes && !classes.has(r.highway)) continue;
    const pts = r.latlngs.map((ll) => map.latLngToLayerPoint(ll));
    for (let k = 0; k + 1 < pts.length; k++) {
      const q = L.LineUtil.closestPointOnSegment(p, pts[k], pts[k + 1]);
      const d = p.distanceTo(q);
      if (d < bestD) { bestD = d; best = q; }
    }
  }
  return best ? map.layerPointToLatLng(best) : null;
}

// ---------------------------------------------------------------- drawn shapes
function ringOf(layer) {
  let ll = layer.getLatLngs();
  while (Array.isArray(ll[0])) ll = ll[0];   // the outer ring
  return ll;
}

function coordsOf(layer) {
  return ringOf(layer).map((p) => [+p.lng.toFixed(7), +p.lat.toFixed(7)]);
}

function shapes() {
  return drawn.getLayers().filter((l) => l.level);
}

function styleShape(layer) {
  layer.setStyle({ ...LEVEL_STYLE[layer.level], ...(layer === state.selected ? SELECTED_STYLE : {}) });
  const path = layer.getElement && layer.getElement();
  if (path) {
    path.classList.add("shape");
    LEVELS_ALL.forEach((lv) => path.classList.remove(`level-${lv}`));
    path.classList.add(`level-${layer.level}`);
    path.dataset.level = layer.level;
    path.dataset.index = shapes().indexOf(layer);
  }
}
const LEVELS_ALL = Object.keys(LEVEL_STYLE);

function adoptShape(layer, level) {
  layer.level = level;
  if (!drawn.hasLayer(layer)) drawn.addLayer(layer);
  if (!layer._airdropEvents) {
    layer._airdropEvents = true;
    layer.on("pm:edit", () => commit("edited"));
    layer.on("pm:intersect", () => status("draw-status",
      "that corner would make the outline cross itself: the shape is kept as it was", true));
    layer.on("click", (ev) => {
      // drawing (a corner inside another shape), removing and the impact-point tool pass the
      // click on to the map
      if (map.pm.globalDrawModeEnabled() || map.pm.globalRemovalModeEnabled() ||
          state.tool === "point") return;
      L.DomEvent.stopPropagation(ev);
      select(layer);
    });
  }
  if (level === "region") {   // one road-network region per scenario: a new one replaces the old
    shapes().filter((s) => s !== layer && s.level === "region").forEach((s) => drawn.removeLayer(s));
  }
  styleShape(layer);
}

// drop repeated corners (a double-click puts two clicks on one spot)
function dedupCorners(layer) {
  const ring = ringOf(layer), out = [];
  for (const p of ring) {
    const q = out[out.length - 1];
    if (!q || map.latLngToLayerPoint(p).distanceTo(map.latLngToLayerPoint(q)) > 3) out.push(p);
  }
  if (out.length > 3 && map.latLngToLayerPoint(out[0]).distanceTo(
    map.latLngToLayerPoint(out[out.length - 1])) <= 3) out.pop();
  if (out.length !== ring.length) layer.setLatLngs([out]);
}

function select(layer) {
  const prev = state.selected;
  state.selected = layer && drawn.hasLayer(layer) ? layer : null;
  if (prev && drawn.hasLayer(prev)) styleShape(prev);
  if (state.selected) styleShape(state.selected);
  renderShapeList();
}

function snapshotNow() {
  return JSON.stringify({ shapes: shapes().map((l) => [l.level, coordsOf(l)]), impact: state.impact });
}

// after every change of the drawing: remember the state before it (undo), redraw the list,
// ask for a new preview
function commit(why) {
  if (state.restoring) return;
  const snap = snapshotNow();
  if (snap === state.snapshot) return;
  if (state.snapshot !== null) state.history.push(state.snapshot);
  if (state.history.length > 200) state.history.shift();
  state.snapshot = snap;
  markDirty();
  shapes().forEach(styleShape);
  renderShapeList();
  schedulePreview();
  $("btn-undo").disabled = state.history.length === 0;
  document.body.dataset.lastChange = why || "";
}

function restore(snap) {
  const s = JSON.parse(snap);
  state.restoring = true;
  const wasEditing = map.pm.globalEditModeEnabled(), wasDragging = map.pm.globalDragModeEnabled();
  if (wasEditing) map.pm.disableGlobalEditMode();
  if (wasDragging) map.pm.disableGlobalDragMode();
  drawn.clearLayers();
  state.selected = null;
  for (const [level, coords] of s.shapes) {
    adoptShape(L.polygon(coords.map(([lon, lat]) => [lat, lon])), level);
  }
  setImpact(s.impact);
  if (wasEditing) map.pm.enableGlobalEditMode();
  if (wasDragging) map.pm.enableGlobalDragMode();
  state.restoring = false;
  state.snapshot = snap;
}

function undo() {
  if (!state.history.length) return;
  restore(state.history.pop());
  $("btn-undo").disabled = state.history.length === 0;
  markDirty();
  renderShapeList();
  schedulePreview();
}

function resetHistory() {
  state.history = [];
  state.snapshot = snapshotNow();
  $("btn-undo").disabled = true;
}

function deleteSelected() {
  if (!state.selected) return;
  drawn.removeLayer(state.selected);
  state.selected = null;
  commit("deleted");
}

function setSelectedLevel() {
  const s = state.selected;
  if (!s) return;
  adoptShape(s, $("level").value);
  commit("level");
}

function setImpact(lonlat) {
  state.impact = lonlat || null;
  if (state.impactMarker) { map.removeLayer(state.impactMarker); state.impactMarker = null; }
  if (state.impact) {
    state.impactMarker = L.circleMarker([state.impact[1], state.impact[0]], {
      radius: 7, color: "#600060", fillColor: "#ff40ff", fillOpacity: 1, weight: 2,
      pmIgnore: true, className: "impact-point", interactive: false,
    }).addTo(map);
  }
  $("impact-text").textContent = state.impact
    ? `${state.impact[1].toFixed(5)} N, ${state.impact[0].toFixed(5)} E` : "none";
}

function renderShapeList() {
  const list = $("shape-list");
  list.replaceChildren();
  shapes().forEach((s, i) => {
    const li = document.createElement("li");
    li.dataset.index = i;
    li.dataset.level = s.level;
    li.className = "shape-item" + (s === state.selected ? " selected" : "");
    const sw = document.createElement("span");
    sw.className = `swatch swatch-${s.level}`;
    li.append(sw, `${i + 1}. ${LEVEL_LABEL[s.level]} (${coordsOf(s).length} corners)`);
    li.addEventListener("click", () => select(s));
    list.appendChild(li);
  });
  const sel = state.selected;
  $("selected-text").textContent = sel
    ? `${shapes().indexOf(sel) + 1}. ${LEVEL_LABEL[sel.level]}` : "none (click a shape)";
  $("selected-text").dataset.level = sel ? sel.level : "";
  $("btn-set-level").disabled = !sel;
  $("btn-delete").disabled = !sel;
}

function setPointTool(on) {
  state.tool = on ? "point" : null;
  $("tool-point").classList.toggle("active", on);
  map.getContainer().classList.toggle("tool-point", on);
  if (on) map.pm.disableDraw();
}

// ---------------------------------------------------------------- legend, colour bar, cursor
const LUT = [];
for (let k = 0; k < 256; k++) {
  const h = PREVIEW_LUT_HEX.slice(6 * k, 6 * k + 6);
  LUT.push([parseInt(h.slice(0, 2), 16), parseInt(h.slice(2, 4), 16), parseInt(h.slice(4, 6), 16)]);
}
const LUT_INDEX = new Map(LUT.map((c, k) => [c.join(","), k]));

const Legend = L.Control.extend({
  options: { position: "bottomright" },
  onAdd() {
    const div = L.DomUtil.create("div", "legend");
    div.id = "legend";
    L.DomEvent.disableClickPropagation(div);
    const title = L.DomUtil.create("div", "legend-title", div);
    title.textContent = "cost-map value (preview)";
    const bar = L.DomUtil.create("canvas", "colour-bar", div);
    bar.id = "colour-bar";
    bar.width = 256;
    bar.height = 12;
    const g = bar.getContext("2d");
    LUT.forEach(([r, gg, b], k) => { g.fillStyle = `rgb(${r},${gg},${b})`; g.fillRect(k, 0, 1, 12); });
    const ticks = L.DomUtil.create("div", "ticks", div);
    ticks.innerHTML = "<span>0 (none)</span><span>0.5</span><span>1</span>";
    const stale = L.DomUtil.create("div", "stale-note", div);
    stale.id = "preview-stale";
    const zones = L.DomUtil.create("div", "zone-legend", div);
    for (const lv of LEVELS_ALL) {
      const st = LEVEL_STYLE[lv];
      const row = L.DomUtil.create("div", "zone-row", zones);
      row.innerHTML = `<svg width="34" height="12"><line x1="1" y1="6" x2="33" y2="6" stroke="${st.color}" ` +
        `stroke-width="${st.weight}" stroke-dasharray="${st.dashArray || ""}"/></svg>`;
      row.append(LEVEL_LABEL[lv]);
    }
    return div;
  },
});
new Legend().addTo(map);

function markStale(stale, why) {
  const img = state.overlay && state.overlay.getElement();
  if (img) img.classList.toggle("stale", stale);
  $("legend").dataset.stale = stale ? "1" : "0";
  $("preview-stale").textContent = stale ? `preview out of date: ${why}` : "";
}

function valueAt(latlng) {
  const px = state.pixels;
  if (!px) return null;
  const { west, east, south, north } = px.bounds;
  const fx = (latlng.lng - west) / (east - west), fy = (north - latlng.lat) / (north - south);
  if (!(fx >= 0 && fx < 1 && fy >= 0 && fy < 1)) return null;
  const i = Math.floor(fx * px.w), j = Math.floor(fy * px.h), o = 4 * (j * px.w + i);
  const d = px.data;
  if (d[o + 3] === 0) return 0;
  const k = LUT_INDEX.get(`${d[o]},${d[o + 1]},${d[o + 2]}`);
  if (k !== undefined) return k / 255;
  let best = 0, bd = Infinity;   // a colour off the table (should not happen: PNG is lossless)
  LUT.forEach((c, kk) => {
    const e = (c[0] - d[o]) ** 2 + (c[1] - d[o + 1]) ** 2 + (c[2] - d[o + 2]) ** 2;
    if (e < bd) { bd = e; best = kk; }
  });
  return best / 255;
}

function loadPixels(url, r) {
  const img = new Image();
  img.onload = () => {
    const c = document.createElement("canvas");
    c.width = img.width; c.height = img.height;
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    state.pixels = { w: img.width, h: img.height, bounds: r.bounds,
                     data: g.getImageData(0, 0, img.width, img.height).data };
  };
  img.src = url;
}

map.on("mousemove", (ev) => {
  const v = valueAt(ev.latlng);
  const stale = $("legend").dataset.stale === "1" ? " (out of date)" : "";
  $("cursor-pos").textContent = `${ev.latlng.lat.toFixed(5)} N ${ev.latlng.lng.toFixed(5)} E` +
    (v === null ? "" : ` · cost-map value ${v.toFixed(2)}${stale}`);
  $("cursor-pos").dataset.value = v === null ? "" : v.toFixed(4);
});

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
  const list = shapes();
  const polys = (lv) => list.filter((s) => s.level === lv).map((s) => ({ polygon: coordsOf(s) }));
  m.zones = list.filter((s) => ["high", "medium", "low"].includes(s.level))
    .map((s) => ({ level: s.level, polygon: coordsOf(s) }));
  m.exclusions = polys("exclusion");
  m.constant = polys("constant");
  const region = list.find((s) => s.level === "region");
  if (region) roads.region = coordsOf(region); else delete roads.region;
  if (state.impact) roads.impact_point = state.impact; else delete roads.impact_point;
  m.roads = roads;
  return m;
}

function fromSpec(m) {
  state.mapRef = m.map || state.config.default_map;
  if (m.origin) state.origin = [m.origin[0], m.origin[1]];
  const roads = m.roads || {};
  $("mode").value = m.mode || "roads";
  $("all-roads-equal").checked = !!roads.all_roads_equal;
  for (const p of PARAMS) setParam(p, roads[p] === undefined ? 1.0 : roads[p]);
  const levels = { high: 0.99, medium: 0.66, low: 0.33, ...(m.levels || {}) };
  for (const lv of ["high", "medium", "low"]) $("level-" + lv).value = levels[lv];
  const shape = m.shape || [250, 250];
  $("grid-nx").value = shape[0];
  $("grid-ny").value = shape[1];
  const list = [];
  for (const z of m.zones || []) list.push([z.level, z.polygon]);
  for (const c of m.exclusions || []) list.push(["exclusion", c.polygon]);
  for (const c of m.constant || []) list.push(["constant", c.polygon]);
  if (roads.region) list.push(["region", roads.region]);
  restore(JSON.stringify({ shapes: list, impact: roads.impact_point || null }));
  resetHistory();
  renderShapeList();
}

function setParam(p, v) {
  $(p).value = v;
  $(p + "-range").value = v;
}

// ---------------------------------------------------------------- wind
// The scenario's constant wind is the velocity the air moves TOWARDS [north, east, up] (m/s);
// people say where the wind comes FROM.  "from" theta (clockwise from north) and speed s:
// towards north = -s cos(theta), towards east = -s sin(theta).
function towardsFromSpeedFrom(speed, fromDeg) {
  return [-speed * Math.cos(fromDeg * DEG), -speed * Math.sin(fromDeg * DEG)];
}

function speedFromOf(north, east) {
  const speed = Math.hypot(north, east);
  const from = speed > 0 ? ((Math.atan2(-east, -north) / DEG) + 360) % 360 : 0;
  return [speed, from];
}

const COMPASS = ["north", "north-east", "east", "south-east", "south", "south-west", "west",
  "north-west"];

function describeWind() {
  const s = Number($("wind-speed").value), f = Number($("wind-from").value);
  const [n, e] = towardsFromSpeedFrom(s, f);
  const fromName = COMPASS[Math.round(((f % 360) + 360) % 360 / 45) % 8];
  $("wind-towards").textContent = s > 0
    ? `Wind from ${f.toFixed(0)}° (from the ${fromName}) at ${s.toFixed(1)} m/s. The scenario ` +
      `stores the velocity the air moves TOWARDS: north ${n.toFixed(2)} m/s, east ${e.toFixed(2)} m/s.`
    : "No wind (calm).";
  $("wind-towards").dataset.north = n.toFixed(3);
  $("wind-towards").dataset.east = e.toFixed(3);
}

function showWindKind() {
  const k = $("wind-kind").value;
  $("wind-constant").hidden = k !== "constant";
  $("wind-bundled").hidden = k !== "bundled";
  $("wind-upload").hidden = k !== "file";
  if (k === "bundled") showWindPlot($("wind-bundled-file").value);
  else if (k === "file" && $("wind-file-choice").value) showWindPlot($("wind-file-choice").value);
  else { $("wind-plot").hidden = true; }
  if (k !== "file") $("wind-summary").replaceChildren();
}

function showWindPlot(file) {
  const img = $("wind-plot");
  if (!file) { img.hidden = true; return; }
  img.onerror = () => { img.hidden = true; };
  img.onload = () => { img.hidden = false; };
  img.src = "/api/wind/plot?file=" + encodeURIComponent(file);
}

function windSpec() {
  const base = (state.base && state.base.wind) || {};
  const w = {};
  if (base.out_of_bounds) w.out_of_bounds = base.out_of_bounds;
  const k = $("wind-kind").value;
  if (k === "constant") {
    const [n, e] = towardsFromSpeedFrom(Number($("wind-speed").value), Number($("wind-from").value));
    w.kind = "constant";
    w.velocity_ms = [+n.toFixed(4), +e.toFixed(4), 0.0];
  } else if (k === "bundled") {
    w.kind = "profile";
    w.file = $("wind-bundled-file").value;
  } else {
    w.kind = "file";
    w.file = $("wind-file-choice").value;
    for (const key of ["format", "origin", "box_m", "resolution_m", "altitude_step_m"]) {
      if (base.kind === "file" && base[key] !== undefined) w[key] = base[key];
    }
    const t = $("wind-time").value.trim();
    if (t) w.time = /^\d+$/.test(t) ? Number(t) : t;
  }
  return w;
}

function addWindChoice(file) {
  const sel = $("wind-file-choice");
  if (![...sel.options].some((o) => o.value === file)) {
    const o = document.createElement("option");
    o.value = o.textContent = file;
    sel.appendChild(o);
  }
  sel.value = file;
}

function fromWind(w) {
  w = w || { kind: "constant", velocity_ms: [0, 0, 0] };
  if (w.kind === "constant") {
    const [s, f] = speedFromOf(w.velocity_ms[0], w.velocity_ms[1]);
    $("wind-kind").value = "constant";
    $("wind-speed").value = +s.toFixed(2);
    $("wind-from").value = +f.toFixed(1);
  } else if (String(w.file).startsWith("bundled:")) {
    $("wind-kind").value = "bundled";
    const sel = $("wind-bundled-file");
    if (![...sel.options].some((o) => o.value === w.file)) {
      const o = document.createElement("option");
      o.value = o.textContent = w.file;
      sel.appendChild(o);
    }
    sel.value = w.file;
  } else {
    $("wind-kind").value = "file";
    addWindChoice(w.file);
    $("wind-time").value = w.time === undefined || w.time === null ? "" : String(w.time);
  }
  describeWind();
  showWindKind();
}

async function loadWinds() {
  let r;
  try { r = await api("GET", "/api/winds"); } catch (e) {
    r = { bundled: [{ file: "bundled:p3_dropsonde_20200117.csv",
                      label: "P-3 dropsonde, 17 Jan 2020 (bundled)" }], files: [] };
  }
  const sel = $("wind-bundled-file");
  sel.replaceChildren();
  for (const b of r.bundled || []) {
    const o = document.createElement("option");
    o.value = b.file;
    o.textContent = b.label || b.file;
    sel.appendChild(o);
  }
  const cur = $("wind-file-choice").value;
  $("wind-file-choice").replaceChildren();
  for (const f of r.files || []) addWindChoice(f);
  if (cur) addWindChoice(cur);
}

function showWindSummary(r) {
  const t = $("wind-summary");
  t.replaceChildren();
  const row = (a, b, cls) => {
    const tr = document.createElement("tr");
    if (cls) tr.className = cls;
    for (const c of [a, b]) { const td = document.createElement("td"); td.textContent = c; tr.appendChild(td); }
    t.appendChild(tr);
  };
  const summary = r.summary || [];
  if (!summary.some(([q]) => q === "kind")) row("kind", r.kind);
  for (const [q, v] of summary) row(q, String(v));
  if (r.qc) {
    row("quality control", `${r.qc.verdict || ""} (${(r.qc.items || []).length} notes)`, "qc");
    for (const it of r.qc.items || []) {
      const where = it.altitude_lo_m !== null && it.altitude_lo_m !== undefined
        ? ` at ${Math.round(it.altitude_lo_m)}–${Math.round(it.altitude_hi_m)} m` : "";
      row(`QC: ${it.check}`, `${it.action} ${it.count}${where}${it.detail ? ": " + it.detail : ""}`, "qc-item");
    }
  }
}

async function uploadWind() {
  clearErrors();
  const f = $("wind-file").files[0];
  if (!f) { showError({ field: "wind.file", message: "choose a file first" }, "wind-status"); return; }
  status("wind-status", "reading ...");
  const t = $("wind-time").value.trim();
  const q = "?name=" + encodeURIComponent(f.name) + (t ? "&time=" + encodeURIComponent(t) : "");
  try {
    const r = await api("POST", "/api/wind" + q, f);
    addWindChoice(r.file);
    showWindSummary(r);
    if (r.plot) showWindPlot(r.file);
    status("wind-status", `${r.file} read (${r.kind})`);
    markDirty();
  } catch (e) { showError(e.field ? e : { field: "wind.file", message: e.message }, "wind-status"); }
}

// ---------------------------------------------------------------- whole scenario
function scenarioDict() {
  const sc = JSON.parse(JSON.stringify(state.base));
  sc.costmap = costmapSpec();
  sc.site = { ...(sc.site || {}), latitude_deg: state.origin[0], longitude_deg: state.origin[1] };
  sc.montecarlo = { ...(sc.montecarlo || {}), runs: Number($("run-runs").value) };
  const ticked = [...document.querySelectorAll("#run-policies input:checked")].map((b) => b.dataset.policy);
  if (ticked.length) sc.montecarlo.policies = ticked;
  sc.planner = { ...(sc.planner || {}), samples: Number($("run-samples").value) };
  sc.wind = windSpec();
  sc.release = { ...(sc.release || {}), altitude_m: Number($("run-altitude").value) };
  return sc;
}

function fromScenario(sc) {
  state.base = sc;
  fromSpec(sc.costmap || state.config.default_costmap);
  $("run-runs").value = sc.montecarlo.runs;
  $("run-samples").value = sc.planner.samples;
  $("run-altitude").value = sc.release.altitude_m;
  showPolicies(sc.montecarlo.policies || ["fixed"]);
  fromWind(sc.wind);
}

// the thesis's two policies (fixed transition altitude, onboard optimizer), and any other the
// loaded scenario names; the schema checks the names
function showPolicies(chosen) {
  const box = $("run-policies");
  box.replaceChildren();
  for (const p of [...new Set(["fixed", "optimized", ...chosen])]) {
    const label = document.createElement("label");
    label.className = "inline";
    const cb = document.createElement("input");
    cb.type = "checkbox"; cb.dataset.policy = p; cb.checked = chosen.includes(p);
    cb.addEventListener("change", markDirty);
    label.append(cb, p);
    box.appendChild(label);
  }
}

function markDirty() {
  if (state.restoring) return;
  state.dirty = true;
  document.body.dataset.dirty = "1";
}

function markClean() {
  state.dirty = false;
  document.body.dataset.dirty = "0";
}

// ---------------------------------------------------------------- preview
function schedulePreview() {
  clearTimeout(state.previewTimer);
  if (state.overlay) markStale(true, "the inputs changed; updating ...");
  state.previewTimer = setTimeout(preview, 250);
}

async function preview() {
  const seq = ++state.previewSeq;
  const spec = costmapSpec();
  const key = JSON.stringify(spec);
  status("preview-status", "computing ...");
  const t0 = performance.now();
  try {
    const r = await api("POST", "/api/preview", spec);
    if (seq !== state.previewSeq) return;   // a newer request is on its way
    const url = "data:image/png;base64," + r.png;
    const b = r.bounds;
    const bounds = [[b.south, b.west], [b.north, b.east]];
    if (!state.overlay) {
      state.overlay = L.imageOverlay(url, bounds, { pane: "preview", interactive: false,
        pmIgnore: true, opacity: Number($("preview-opacity").value), className: "preview-image" });
      if ($("show-preview").checked) state.overlay.addTo(map);
      state.gridOutline = L.rectangle(bounds, { pane: "preview", pmIgnore: true, interactive: false,
        fill: false, color: "#555", weight: 1, dashArray: "6 4", className: "grid-outline" }).addTo(map);
    } else {
      state.overlay.setUrl(url);
      state.overlay.setBounds(L.latLngBounds(bounds));
      state.gridOutline.setBounds(bounds);
    }
    const img = state.overlay.getElement();
    if (img) { img.id = "preview-image"; img.dataset.hash = r.hash; }
    state.previewHash = r.hash;
    document.body.dataset.previewHash = r.hash;
    loadPixels(url, r);
    state.previewShown = key;
    clearFieldErrors("costmap");
    markStale(JSON.stringify(costmapSpec()) !== key, "the inputs changed; updating ...");
    status("preview-status", `${r.shape[0]} x ${r.shape[1]} cells, max ${r.max.toFixed(2)}; ` +
           `${r.seconds.toFixed(2)} s on the server, ${((performance.now() - t0) / 1000).toFixed(2)} s in all`);
  } catch (e) {
    if (seq !== state.previewSeq) return;
    if (state.overlay) markStale(true, "the last change could not be previewed");
    showError(e, "preview-status");
  }
}

function clearFieldErrors(prefix) {
  document.querySelectorAll(".field-error").forEach((e) => {
    if ((e.dataset.field || "").startsWith(prefix)) {
      const c = $(e.dataset.for);
      if (c) c.classList.remove("invalid");
      e.remove();
    }
  });
}

// ---------------------------------------------------------------- map files
async function uploadMap() {
  clearErrors();
  const f = $("map-file").files[0];
  if (!f) { showError({ field: "map upload", message: "choose a file first" }, "map-status"); return; }
  const limit = state.config.max_upload_bytes;
  if (f.size > limit) {
    showError({ field: "map upload", message: `${f.size} bytes is too large: at most ${limit} bytes` }, "map-status");
    return;
  }
  status("map-status", "uploading ...");
  try {
    const r = await api("POST", "/api/map?name=" + encodeURIComponent(f.name), f);
    state.mapRef = r.map;
    showMap(r);
    status("map-status", `${r.features} features read`);
    markDirty();
    schedulePreview();
  } catch (e) { showError(e.field ? e : { field: "map upload", message: e.message }, "map-status"); }
}

function showMap(r, origin) {
  const o = origin || r.origin;   // the frame origin: a loaded scenario's own, else the map's centre
  if (o) state.origin = [o[0], o[1]];
  $("map-name").textContent = r.name;
  showCredit(r.credit);
  showHighways(r.highways || []);
  drawMap(r.geojson);
  fitMap();
}

function showCredit(credit) {
  if (state.credit) map.attributionControl.removeAttribution(state.credit);
  state.credit = credit || "";
  if (state.credit) map.attributionControl.addAttribution(state.credit);
  $("credit").textContent = state.credit || "(no OpenStreetMap data in this map)";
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
      markDirty();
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

// ---------------------------------------------------------------- scenario files
async function saveScenario(overwrite) {
  clearErrors();
  const path = $("scenario-path").value;
  try {
    const r = await api("POST", "/api/scenario/save", { path, scenario: scenarioDict(),
                                                        overwrite: !!overwrite });
    status("file-status", `saved ${r.path}`);
    markClean();
  } catch (e) {
    if (e.status === 409 && e.code === "exists" && !overwrite) {
      if (window.confirm(`"${path}" already exists in the working folder. Replace it?`)) {
        await saveScenario(true);
      } else {
        status("file-status", `not saved: "${path}" exists and was kept as it is`, true);
      }
      return;
    }
    showError(e, "file-status");
  }
}

async function loadScenario() {
  clearErrors();
  if (state.dirty && !window.confirm("The drawing has unsaved changes. Load the file anyway?")) return;
  try {
    const r = await api("GET", "/api/scenario/load?path=" + encodeURIComponent($("scenario-path").value));
    fromScenario(r.scenario);
    const cm = r.scenario.costmap || {};
    await loadMapRef(state.mapRef, cm.origin);
    status("file-status", `loaded ${r.path}`);
    markClean();
    schedulePreview();
  } catch (e) { showError(e.field ? e : { field: "path", message: e.message }, "file-status"); }
}

// ---------------------------------------------------------------- runs
async function startRun() {
  clearErrors();
  try {
    const r = await api("POST", "/api/run", { scenario: scenarioDict() });
    status("run-stage", "started");
    attach(r.id);
    loadRuns();
  } catch (e) { showError(e, "run-stage"); }
}

// follow run `id` (a new one, or one found running when the page was opened)
function attach(id) {
  state.runId = id;
  clearTimeout(state.pollTimer);
  $("btn-run").disabled = true;
  $("btn-cancel-run").disabled = false;
  $("run-progress").dataset.run = id;
  poll(id);
}

function detach() {
  $("btn-run").disabled = false;
  $("btn-cancel-run").disabled = true;
  state.runId = null;
}

async function poll(id) {
  if (state.runId !== id) return;
  let r;
  try { r = await api("GET", "/api/run/" + encodeURIComponent(id)); } catch (e) {
    status("run-stage", e.message, true); detach(); return;
  }
  $("run-progress").value = r.fraction || 0;
  $("run-progress").dataset.state = r.state;
  if (r.state === "done") {
    status("run-stage", `done in ${Number(r.seconds || 0).toFixed(1)} s`);
    detach();
    showResults(r);
    loadRuns();
  } else if (r.state === "failed") {
    detach();
    showError({ field: r.field || null, message: r.error || "the run failed" }, "run-stage");
    loadRuns();
  } else if (r.state === "cancelled") {
    status("run-stage", "cancelled");
    detach();
    loadRuns();
  } else {
    status("run-stage", `${r.stage || r.state} (${Math.round(100 * (r.fraction || 0))} %)`);
    state.pollTimer = setTimeout(() => poll(id), 400);
  }
}

async function cancelRun() {
  const id = state.runId;
  if (!id) return;
  $("btn-cancel-run").disabled = true;
  status("run-stage", "cancelling ...");
  try { await api("POST", `/api/run/${encodeURIComponent(id)}/cancel`, {}); } catch (e) {
    status("run-stage", e.message, true);
    $("btn-cancel-run").disabled = false;
  }
}

async function loadRuns() {
  let r;
  try { r = await api("GET", "/api/runs"); } catch (e) { return null; }
  const ul = $("past-runs");
  ul.replaceChildren();
  for (const run of r.runs || []) {
    const li = document.createElement("li");
    li.dataset.run = run.id;
    li.dataset.state = run.state;
    const a = document.createElement("a");
    a.href = "#";
    a.textContent = `${run.id} · ${run.name || ""} · ${run.state}` +
      (run.state === "running" ? ` ${Math.round(100 * (run.progress || 0))} %` : "");
    a.addEventListener("click", (ev) => { ev.preventDefault(); openRun(run.id); });
    li.appendChild(a);
    ul.appendChild(li);
  }
  return r;
}

async function openRun(id) {
  try {
    const r = await api("GET", "/api/run/" + encodeURIComponent(id));
    if (r.state === "done") showResults(r);
    else if (r.state === "queued" || r.state === "running") attach(id);
    else status("run-stage", `run ${id}: ${r.state}${r.error ? ": " + r.error : ""}`, r.state === "failed");
  } catch (e) { status("run-stage", e.message, true); }
}

const METRIC_ROWS = [["50 % CEP [m]", "cep50_m", 1], ["90 % CEP [m]", "cep90_m", 1],
  ["mean error north [m]", "mean_error_north_m", 1], ["mean error east [m]", "mean_error_east_m", 1],
  ["exclusion hits", "exclusion_hits", 0], ["median road distance [m]", "road_median_m", 1],
  ["mean cost-map value at impact", "mean_costmap_value", 3]];

function cell(tag, text) { const c = document.createElement(tag); c.textContent = text; return c; }

function showResults(r) {
  $("results").hidden = false;
  $("result-id").textContent = r.id;
  const t = $("metrics-table");
  t.replaceChildren();
  const metrics = r.metrics || {};
  const names = Object.keys(metrics);
  const head = document.createElement("tr");
  head.append(...["metric", ...names].map((n) => cell("th", n)));
  t.appendChild(head);
  for (const [label, key, digits] of METRIC_ROWS) {
    if (!names.some((n) => metrics[n][key] !== undefined && metrics[n][key] !== null)) continue;
    const tr = document.createElement("tr");
    tr.dataset.metric = key;
    tr.append(cell("td", label), ...names.map((n) => {
      const v = metrics[n][key];
      return cell("td", v === undefined || v === null ? "" : Number(v).toFixed(digits));
    }));
    t.appendChild(tr);
  }
  const dl = $("downloads");
  dl.replaceChildren();
  const links = r.links || {};
  for (const [name, url] of Object.entries(links)) {
    const a = document.createElement("a");
    a.href = url; a.download = name; a.textContent = name; a.dataset.file = name;
    dl.append(a, " ");
  }
  const figs = $("figures");
  figs.replaceChildren();
  for (const [name, url] of Object.entries(r.files || {})) {
    if (!url.endsWith(".png")) continue;
    const a = document.createElement("a");
    a.href = url; a.target = "_blank";
    const img = document.createElement("img");
    img.src = url; img.alt = name; img.dataset.figure = name;
    a.appendChild(img);
    figs.appendChild(a);
  }
  showResultLayers(r.id);
}

function clearResultLayers() {
  Object.values(state.resultLayers).forEach((g) => map.removeLayer(g));
  state.resultLayers = {};
  $("result-layers").replaceChildren();
}

function resultStyle(layer, colour, props) {
  const base = { pane: "results", pmIgnore: true, className: `result result-${layer}` };
  switch (layer) {
    case "release_box": return { ...base, color: "#1b4fa0", weight: 2, dashArray: "6 4", fillOpacity: 0.05 };
    case "line_of_control": return { ...base, color: "#7b2cbf", weight: 3 };
    case "cep": return { ...base, color: colour, weight: 2, fill: false,
                         dashArray: props.level === 90 ? "8 5" : null };
    default: return { ...base, color: colour, weight: 2 };
  }
}

function resultPoint(layer, colour, latlng) {
  const base = { pane: "results", pmIgnore: true, className: `result result-${layer}` };
  if (layer === "impacts") return L.circleMarker(latlng, { ...base, radius: 3.5, color: colour, fillColor: colour, fillOpacity: 0.8, weight: 1 });
  if (layer === "exclusion_hits") return L.circleMarker(latlng, { ...base, radius: 6, color: "#ff0000", fillColor: "#000", fillOpacity: 0.9, weight: 2 });
  if (layer === "aim_point") return L.circleMarker(latlng, { ...base, radius: 8, color: "#000", fillColor: "#ffea00", fillOpacity: 1, weight: 2 });
  if (layer === "carp") return L.circleMarker(latlng, { ...base, radius: 6, color: "#1b4fa0", fillColor: "#fff", fillOpacity: 1, weight: 3 });
  return L.circleMarker(latlng, { ...base, radius: 5, color: colour });
}

async function showResultLayers(id) {
  clearResultLayers();
  let fc;
  try { fc = await api("GET", `/api/run/${encodeURIComponent(id)}/layers`); } catch (e) {
    status("run-stage", `result layers: ${e.message}`, true);
    return;
  }
  const policies = [...new Set((fc.features || []).map((f) => (f.properties || {}).policy).filter(Boolean))];
  const colourOf = (p) => POLICY_COLOURS[Math.max(0, policies.indexOf(p)) % POLICY_COLOURS.length];
  const groups = {};
  for (const f of fc.features || []) {
    const p = f.properties || {};
    const key = p.policy && ["impacts", "cep", "exclusion_hits"].includes(p.layer)
      ? `${p.layer}:${p.policy}` : p.layer;
    (groups[key] = groups[key] || { layer: p.layer, policy: p.policy, features: [] }).features.push(f);
  }
  const keys = Object.keys(groups).sort((a, b) =>
    RESULT_ORDER.indexOf(groups[a].layer) - RESULT_ORDER.indexOf(groups[b].layer) || a.localeCompare(b));
  const box = $("result-layers");
  for (const key of keys) {
    const g = groups[key];
    const colour = g.policy ? colourOf(g.policy) : "#333";
    const layer = L.geoJSON({ type: "FeatureCollection", features: g.features }, {
      pmIgnore: true, pane: "results",
      style: (f) => resultStyle(g.layer, colour, f.properties || {}),
      pointToLayer: (f, ll) => resultPoint(g.layer, colour, ll),
      onEachFeature: (f, l) => {
        const p = f.properties || {};
        const bits = [RESULT_LABEL[p.layer] || p.layer, p.policy, p.level ? `${p.level} %` : "",
          p.radius_m ? `radius ${Number(p.radius_m).toFixed(1)} m` : "",
          p.run !== undefined ? `run ${p.run}` : ""].filter(Boolean);
        l.bindTooltip(bits.join(" · "));
      },
    }).addTo(map);
    state.resultLayers[key] = layer;
    const label = document.createElement("label");
    label.className = "check";
    const cb = document.createElement("input");
    cb.type = "checkbox"; cb.checked = true; cb.dataset.layer = key;
    cb.addEventListener("change", () => (cb.checked ? layer.addTo(map) : map.removeLayer(layer)));
    const sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = g.layer === "release_box" || g.layer === "carp" ? "#1b4fa0"
      : g.layer === "line_of_control" ? "#7b2cbf" : g.layer === "aim_point" ? "#ffea00"
        : g.layer === "exclusion_hits" ? "#000" : colour;
    label.append(cb, sw, `${RESULT_LABEL[g.layer] || g.layer}${g.policy ? " — " + g.policy : ""}` +
      (g.layer === "impacts" || g.layer === "exclusion_hits" ? ` (${g.features.length})` : ""));
    box.appendChild(label);
  }
}

// ---------------------------------------------------------------- start
function bindControls() {
  map.on("pm:create", (e) => {
    dedupCorners(e.layer);
    adoptShape(e.layer, $("level").value);
    select(e.layer);
    commit("created");
  });
  map.on("pm:remove", (e) => {
    if (e.layer === state.selected) state.selected = null;
    commit("removed");
  });
  map.on("pm:intersect", () => status("draw-status",
    "that corner would make the outline cross itself: it was not added", true));
  map.on("pm:drawstart", () => { setPointTool(false); status("draw-status", ""); });
  map.on("click", (ev) => {
    if (state.tool === "point") {
      const snapped = snapToRoad(ev.latlng) || ev.latlng;
      setImpact([+snapped.lng.toFixed(7), +snapped.lat.toFixed(7)]);
      setPointTool(false);
      commit("impact");
    } else if (!map.pm.globalDrawModeEnabled()) {
      select(null);
    }
  });
  $("tool-point").addEventListener("click", () => setPointTool(state.tool !== "point"));
  $("btn-set-level").addEventListener("click", setSelectedLevel);
  $("btn-delete").addEventListener("click", deleteSelected);
  $("btn-undo").addEventListener("click", undo);
  for (const p of PARAMS) {
    $(p + "-range").addEventListener("input", () => { $(p).value = $(p + "-range").value; markDirty(); schedulePreview(); });
    $(p).addEventListener("change", () => { $(p + "-range").value = $(p).value; markDirty(); schedulePreview(); });
  }
  for (const id of ["mode", "all-roads-equal", "grid-nx", "grid-ny", "level-high", "level-medium",
                    "level-low"]) {
    $(id).addEventListener("change", () => { markDirty(); schedulePreview(); });
  }
  for (const id of ["run-runs", "run-samples", "run-altitude", "wind-speed", "wind-from",
                    "wind-time", "wind-bundled-file", "wind-file-choice", "wind-kind"]) {
    $(id).addEventListener("change", () => {
      markDirty(); describeWind(); if (id.startsWith("wind")) showWindKind();
      clearFieldErrors(id.startsWith("wind") ? "wind" : "");
    });
  }
  $("wind-speed").addEventListener("input", describeWind);
  $("wind-from").addEventListener("input", describeWind);
  $("show-preview").addEventListener("change", () => {
    if (!state.overlay) return;
    if ($("show-preview").checked) state.overlay.addTo(map); else map.removeLayer(state.overlay);
  });
  $("preview-opacity").addEventListener("input", () => state.overlay && state.overlay.setOpacity(Number($("preview-opacity").value)));
  $("btn-upload").addEventListener("click", uploadMap);
  $("btn-wind-upload").addEventListener("click", uploadWind);
  $("btn-save").addEventListener("click", () => saveScenario(false));
  $("btn-load").addEventListener("click", loadScenario);
  $("btn-run").addEventListener("click", startRun);
  $("btn-cancel-run").addEventListener("click", cancelRun);
  document.addEventListener("keydown", (ev) => {
    if (["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement.tagName)) return;
    if ((ev.ctrlKey || ev.metaKey) && ev.key === "z") { ev.preventDefault(); undo(); }
    else if (ev.key === "Escape") { map.pm.disableDraw(); setPointTool(false); }
    else if (ev.key === "Delete" || ev.key === "Backspace") deleteSelected();
  });
  // unsaved drawing: the browser asks before the page is left or reloaded
  window.addEventListener("beforeunload", (ev) => {
    if (!state.dirty) return undefined;
    ev.preventDefault();
    ev.returnValue = "";
    return "";
  });
}

async function start() {
  const meta = document.querySelector('meta[name="airdrop-token"]');
  state.token = meta ? meta.getAttribute("content") || "" : "";
  bindControls();
  state.config = await api("GET", "/api/config");
  const o = (state.config.default_costmap || {}).origin || [0, 0];
  map.setView([o[0], o[1]], 14);   // Leaflet needs a view before any layer is added
  if (state.config.tiles) {        // `airdrop studio --tiles URL`: the only thing fetched elsewhere
    L.tileLayer(state.config.tiles, { maxZoom: 19, pmIgnore: true, className: "background-tiles",
      attribution: "background tiles as given with --tiles" }).addTo(map);
  }
  await loadWinds();
  fromScenario(state.config.default_scenario);
  try { await loadMapRef(state.mapRef, state.origin); } catch (e) { showError(e, "map-status"); }
  map.on("layeradd", (e) => { if (e.layer.level) styleShape(e.layer); });
  markClean();
  const runs = await loadRuns();
  if (runs && runs.running) {
    status("run-stage", `run ${runs.running} is going: following it`);
    attach(runs.running);
  }
  document.body.dataset.ready = "1";
  schedulePreview();
}

window.studio = { map, drawn, state, shapes, coordsOf, costmapSpec, scenarioDict,
  towardsFromSpeedFrom, speedFromOf, valueAt };
start();
