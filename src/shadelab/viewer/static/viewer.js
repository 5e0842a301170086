// shadelab's viewer: the controls, the drawing and the mouse, for any transport. The page (page.js, over
// the WebSocket /ws) and the notebook widget (widget.js, over the widget's comm) mount it on an element of
// their own; it sends view requests through `transport.send` and draws the frames it is handed.
// Protocol: see shadelab/viewer/stream.py. No dependencies, no build step.
"use strict";

const DRAG_DEG_PER_PX = 0.4;   // orbit speed
const DRAG_FACTOR = 2;         // while dragging or zooming, frames are asked at 1/2 of each side
const REFINE_MS = 180;         // full resolution once the mouse has been still this long
const ZOOM = [0.3, 8];         // distance limits, as multiples of the scene's own
const SCALES = {error: [1, 2, 4, 8, 16, 32, 64, 128, 255], angle: [0.1, 0.25, 0.5, 1, 2, 4, 8, 16, 45, 180]};
const UNIT = {error: "levels", angle: "°"};


let mounted = 0;  // viewers on this page: each names its radio group of its own

// The viewer's markup, the same on the page and in the widget; elements are found by their sl- class.
const MARKUP = `
<header>
  <strong class="sl-title">shadelab</strong>
  <span class="sl-scene-name"></span>
  <fieldset class="method sl-side-a">
    <label>method <select class="sl-method-a" aria-label="method"></select></label>
    <span class="params sl-params-a"></span>
  </fieldset>
  <fieldset class="sl-views">
    <label><input type="radio" value="shaded" checked> shaded</label>
    <label><input type="radio" value="error"> colour error</label>
    <label><input type="radio" value="angle"> angle error</label>
    <label class="scale">scale <select class="sl-scale" aria-label="colour bar top"></select></label>
    <label class="reference" hidden>against <select class="sl-reference" aria-label="reference"></select></label>
  </fieldset>
  <fieldset>
    <label><input type="checkbox" class="sl-split"> split</label>
  </fieldset>
  <fieldset class="method sl-side-b" hidden>
    <label>right <select class="sl-method-b" aria-label="right method"></select></label>
    <span class="params sl-params-b"></span>
  </fieldset>
  <fieldset>
    <label>format <select class="sl-format" aria-label="image format"></select></label>
    <button type="button" class="sl-reset" title="back to the scene's own camera (or double-click the image)">reset</button>
  </fieldset>
</header>
<main>
  <div class="sl-stage">
    <canvas class="sl-view" width="512" height="512" aria-label="rendered frame"></canvas>
    <div class="side-label left sl-label-a"></div>
    <div class="side-label right sl-label-b" hidden></div>
  </div>
  <div class="sl-colorbar" hidden>
    <span class="sl-cb-min">0</span><img class="sl-cb-img" alt="colour bar"><span class="sl-cb-max"></span>
    <span class="sl-cb-ref"></span>
  </div>
  <div class="sl-stats" aria-live="polite">connecting…</div>
  <div class="sl-error" role="alert" hidden></div>
  <p class="help">drag to orbit · wheel to zoom · double-click to reset · in split mode, drag the line</p>
</main>`;

// Mount a viewer in `root` (its content is replaced). transport: {send(request) -> false when not
// connected, colorbarSrc(view) -> the colour bar image's URL, saved(request)?: called when the frame of a
// full-size request arrives}. Returns {start(methods, scene), ask(low), set(values, ask), status(text),
// frame(meta, blob), ops(msg), error(msg), root}.
export function mountViewer(root, transport) {
root.classList.add("shadelab-viewer");
root.innerHTML = MARKUP;
root.dataset.frames = "0";
const group = "sl-view-" + (++mounted);
for (const r of root.querySelectorAll('.sl-views input[type="radio"]')) r.name = group;
const $ = (name) => root.querySelector(".sl-" + name);
const canvas = $("view");
const ctx = canvas.getContext("2d");

const state = {
  methods: {}, scene: null, nextId: 1, sentAt: 0,
  azimuth: 0, elevation: 0, distance: null,
  view: "shaded", split: false, splitX: 0.5, format: "png",
  images: {a: null, b: null},   // {bitmap, meta} per slot: the latest decoded frames
  decoding: Promise.resolve(), // decodes run in arrival order
  ops: {},                      // "method|span" -> ops message
  sent: new Map(),              // id -> full-size request whose frame has not arrived (transport.saved)
  low: new Set(),               // ids of the reduced-size requests sent while dragging (the last 64)
  drag: null, refineTimer: null, shown: 0, shownAt: [],
};

// ---------------------------------------------------------------- method selectors

function fillMethodSelect(select, chosen) {
  for (const name of Object.keys(state.methods)) {
    const o = document.createElement("option");
    o.value = o.textContent = name;
    select.appendChild(o);
  }
  select.value = chosen;
}

function paramFields(side) {
  const box = $("params-" + side);
  box.replaceChildren();
  const m = state.methods[$("method-" + side).value];
  for (const p of m.params) {
    const label = document.createElement("label");
    label.title = p.help + " (" + p.values_text + ")";
    label.append(p.name + " ");
    let field;
    if (p.type === "choice") {
      field = document.createElement("select");
      for (const c of p.choices) {
        const o = document.createElement("option");
        o.value = o.textContent = c;
        field.appendChild(o);
      }
    } else if (p.words) {
      // an integer or a word (k=auto): a text field offering both
      field = document.createElement("input");
      field.type = "text";
      field.size = 5;
      const list = document.createElement("datalist");
      list.id = "values-" + side + "-" + p.name;
      for (let v = p.min; v <= p.max; v++) list.appendChild(new Option(String(v)));
      for (const w of p.words) list.appendChild(new Option(w));
      field.setAttribute("list", list.id);
      label.appendChild(list);
    } else {
      field = document.createElement("input");
      field.type = "number";
      field.min = p.min;
      field.max = p.max;
      field.step = p.type === "float" ? "any" : 1;
    }
    field.value = p.default;
    field.dataset.param = p.name;
    if (p.only_with) field.dataset.onlyWith = JSON.stringify(p.only_with);
    field.addEventListener("input", () => { field.classList.remove("bad"); showApplicable(side); ask(false); });
    label.appendChild(field);
    box.appendChild(label);
  }
  showApplicable(side);
}

function applies(field, fields) {
  // a parameter declared only with another's value (budget only with k=auto)
  if (!field.dataset.onlyWith) return true;
  return Object.entries(JSON.parse(field.dataset.onlyWith)).every(
    ([name, value]) => fields.some((f) => f.dataset.param === name && f.value.trim() === String(value)));
}

function showApplicable(side) {
  const fields = Array.from($("params-" + side).querySelectorAll("[data-param]"));
  for (const f of fields) f.parentElement.hidden = !applies(f, fields);
}

function specOf(side) {
  const name = $("method-" + side).value;
  const all = Array.from($("params-" + side).querySelectorAll("[data-param]"));
  const fields = all.filter((f) => applies(f, all));
  if (!fields.length) return name;
  return name + ":" + fields.map((f) => f.dataset.param + "=" + f.value.trim()).join(",");
}

// ---------------------------------------------------------------- requests

function ask(low) {
  if (!state.scene) return;
  const s = state.scene;
  const f = low ? DRAG_FACTOR : 1;
  const msg = {
    id: state.nextId++, method: specOf("a"), azimuth: state.azimuth, elevation: state.elevation,
    distance: state.distance, width: Math.max(1, Math.round(s.width / f)),
    height: Math.max(1, Math.round(s.height / f)), view: state.view, format: state.format,
  };
  if (state.split) msg.split = specOf("b");
  const scale = $("scale").value;
  if (state.view !== "shaded" && scale !== "default") msg.scale = scale === "auto" ? "auto" : Number(scale);
  if (state.view !== "shaded" && $("reference").value !== "phong") msg.reference = $("reference").value;
  state.sentAt = performance.now();
  if (!transport.send(msg)) return;
  if (!low) {
    state.sent.set(msg.id, msg);
    if (state.sent.size > 64) state.sent.delete(state.sent.keys().next().value);
  } else {
    state.low.add(msg.id);
    if (state.low.size > 64) state.low.delete(state.low.keys().next().value);
  }
}

function refineSoon() {
  clearTimeout(state.refineTimer);
  state.refineTimer = setTimeout(() => ask(false), REFINE_MS);
}

// ---------------------------------------------------------------- frames in

function onFrame(meta, blob) {
  const req = state.sent.get(meta.id);
  if (req && meta.slot === "a") {
    for (const id of state.sent.keys()) { if (id <= meta.id) state.sent.delete(id); }
    if (transport.saved) transport.saved(req);
  }
  state.decoding = state.decoding.then(() => createImageBitmap(blob)).then((bitmap) => {
    const old = state.images[meta.slot];
    if (old) old.bitmap.close();
    state.images[meta.slot] = {bitmap, meta};
    if (meta.slot === "b" || meta.frames === 1) draw();
  }).catch((e) => showError({error: "could not decode a frame: " + e}));
}

function onOps(msg) {
  state.ops[msg.method + "|" + msg.span_px] = msg;
  showStats();
}

function showError(msg) {
  const box = $("error");
  box.textContent = msg.error;
  box.hidden = false;
  clearTimeout(showError.timer);
  showError.timer = setTimeout(() => { box.hidden = true; }, 6000);
  if (msg.param) {
    const side = msg.param === "split" ? "b" : "a";
    const m = /: (\w+) must be|parameter '(\w+)'/.exec(msg.error);
    const name = m && (m[1] || m[2]);
    const field = name && $("params-" + side).querySelector(`[data-param="${name}"]`);
    if (field) field.classList.add("bad");
  }
}

// ---------------------------------------------------------------- drawing

function draw() {
  const a = state.images.a;
  if (!a) return;
  // the canvas takes the size of the frame drawn (a full-size one; a frame asked at reduced size while
  // dragging is stretched over the canvas as it is): sized from the traits instead, a frame of the old
  // size was stretched into the new canvas when the size changed before its frame came
  const full = !state.low.has(a.meta.id);
  const W = full ? a.meta.width : canvas.width, H = full ? a.meta.height : canvas.height;
  if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
  ctx.imageSmoothingEnabled = true;
  const b = state.split ? state.images.b : null;
  if (!b) {
    ctx.drawImage(a.bitmap, 0, 0, W, H);
  } else {
    const x = Math.round(state.splitX * W);
    for (const [img, x0, x1] of [[a, 0, x], [b, x, W]]) {
      ctx.save();
      ctx.beginPath();
      ctx.rect(x0, 0, x1 - x0, H);
      ctx.clip();
      ctx.drawImage(img.bitmap, 0, 0, W, H);
      ctx.restore();
    }
    ctx.fillStyle = "rgba(255,255,255,0.85)";
    ctx.fillRect(x - 1, 0, 2, H);
  }
  $("label-a").textContent = a.meta.method;
  $("label-b").hidden = !b;
  if (b) $("label-b").textContent = b.meta.method;
  showColorbar(a.meta);
  const now = performance.now();
  state.shownAt.push(now);
  while (state.shownAt.length && state.shownAt[0] < now - 1000) state.shownAt.shift();
  state.shown += 1;
  root.dataset.frames = String(state.shown);
  showStats();
}

function showColorbar(meta) {
  const bar = $("colorbar");
  bar.hidden = !meta.scale;
  if (!meta.scale) return;
  const src = transport.colorbarSrc(meta.view);
  if ($("cb-img").getAttribute("src") !== src) $("cb-img").src = src;
  $("cb-max").textContent = formatNumber(meta.scale.vmax) + " " + meta.scale.unit + (meta.scale.auto ? " (auto)" : "");
  $("cb-ref").textContent = "against " + state.scene.reference + "; grey: not covered";
}

function formatNumber(x) { return Math.abs(x) >= 10 ? x.toFixed(0) : String(Number(x.toPrecision(3))); }

function opsText(meta) {
  const o = meta.ops || state.ops[meta.method + "|" + meta.ops_span_px];
  if (!o) return "ops/px: counting…";
  if (o.error) return "ops/px: " + o.error;
  const parts = Object.entries(o.by_op).map(([op, v]) => formatNumber(v) + " " + op);
  return `${formatNumber(o.per_px)} ops/px (${parts.join(", ")}; ${o.span_px}-px spans, ${o.vectors})`;
}

function statsLine(meta) {
  const ref = meta.reference_ms != null && meta.method !== state.scene.reference
    ? ` + ${state.scene.reference} ${meta.reference_ms.toFixed(1)} ms` : "";
  const note = meta.note ? " · " + meta.note : "";
  // the method's own thread time inside the frame (fill + normalise + light), not the rasterizer's
  const own = meta.method_ns_per_px != null ? ` (method ${meta.method_ns_per_px.toFixed(1)} ns/px)` : "";
  return `${meta.method}: ${meta.ms.toFixed(1)} ms${own}${ref} · ${meta.width}×${meta.height} · ` +
    `${meta.triangles} triangles (${meta.triangles_drawn} drawn) · ${meta.pixels_shaded} px shaded · ` +
    `${opsText(meta)}${note}`;
}

function showStats() {
  const a = state.images.a;
  if (!a) return;
  const lines = [statsLine(a.meta)];
  if (state.split && state.images.b) lines.push(statsLine(state.images.b.meta));
  const fps = state.shownAt.length;
  lines.push(`${fps} ${fps === 1 ? "frame" : "frames"}/s shown`);
  $("stats").textContent = lines.join("\n");
}

// ---------------------------------------------------------------- mouse

function canvasX(ev) {
  const r = canvas.getBoundingClientRect();
  return (ev.clientX - r.left) / r.width;
}

function nearSplit(ev) {
  if (!state.split) return false;
  const r = canvas.getBoundingClientRect();
  return Math.abs(canvasX(ev) - state.splitX) * r.width < 8;
}

canvas.addEventListener("pointerdown", (ev) => {
  canvas.setPointerCapture(ev.pointerId);
  state.drag = {x: ev.clientX, y: ev.clientY, split: nearSplit(ev)};
  canvas.classList.add("dragging");
});

canvas.addEventListener("pointermove", (ev) => {
  if (!state.drag) { canvas.classList.toggle("near-split", nearSplit(ev)); return; }
  if (state.drag.split) {
    state.splitX = Math.min(1, Math.max(0, canvasX(ev)));
    draw();
    return;
  }
  const dx = ev.clientX - state.drag.x, dy = ev.clientY - state.drag.y;
  if (!dx && !dy) return;
  state.drag.x = ev.clientX;
  state.drag.y = ev.clientY;
  state.azimuth = (((state.azimuth - dx * DRAG_DEG_PER_PX) % 360) + 360) % 360;
  state.elevation = Math.min(89, Math.max(-89, state.elevation + dy * DRAG_DEG_PER_PX));
  ask(true);
  refineSoon();
});

function endDrag(ev) {
  if (!state.drag) return;
  const wasSplit = state.drag.split;
  state.drag = null;
  canvas.classList.remove("dragging");
  if (!wasSplit) { clearTimeout(state.refineTimer); ask(false); }
}
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);

canvas.addEventListener("wheel", (ev) => {
  ev.preventDefault();
  const d0 = state.scene.distance;
  state.distance = Math.min(ZOOM[1] * d0, Math.max(ZOOM[0] * d0,
    state.distance * Math.exp(ev.deltaY * 0.0015)), 0.999 * state.scene.far);
  ask(true);
  refineSoon();
}, {passive: false});

function reset() {
  state.azimuth = 0;
  state.elevation = 0;
  state.distance = state.scene.distance;
  ask(false);
}
canvas.addEventListener("dblclick", reset);
$("reset").addEventListener("click", reset);

// ---------------------------------------------------------------- controls

function fillScales() {
  const sel = $("scale");
  sel.replaceChildren();
  const label = sel.closest("label");
  label.hidden = state.view === "shaded";
  // the reference choice: phong, and truth where the scene is an analytic primitive (sphere, torus)
  $("reference").closest("label").hidden = state.view === "shaded" || state.scene.references.length < 2;
  if (state.view === "shaded") return;
  const def = state.scene.default_scale[state.view];
  for (const [value, text] of [["default", `${formatNumber(def)} ${UNIT[state.view]}`], ["auto", "auto"],
    ...SCALES[state.view].filter((v) => v !== def).map((v) => [String(v), `${v} ${UNIT[state.view]}`])]) {
    const o = document.createElement("option");
    o.value = value;
    o.textContent = text;
    sel.appendChild(o);
  }
}

function wireControls() {
  $("method-a").addEventListener("change", () => { paramFields("a"); ask(false); });
  $("method-b").addEventListener("change", () => { paramFields("b"); ask(false); });
  for (const r of root.querySelectorAll('.sl-views input[type="radio"]')) {
    r.addEventListener("change", () => { state.view = r.value; fillScales(); ask(false); });
  }
  $("scale").addEventListener("change", () => ask(false));
  $("reference").addEventListener("change", () => ask(false));
  $("split").addEventListener("change", () => {
    state.split = $("split").checked;
    $("side-b").hidden = !state.split;
    if (!state.split) state.images.b = null;
    ask(false);
  });
  $("format").addEventListener("change", () => { state.format = $("format").value; ask(false); });
}

// A method spec (as the registry prints it) into a side's selector and parameter fields.
function showSpec(side, spec) {
  const [name, rest] = spec.split(":", 2);
  if (!(name in state.methods)) return;
  if ($("method-" + side).value !== name) { $("method-" + side).value = name; paramFields(side); }
  for (const kv of (rest || "").split(",").filter(Boolean)) {
    const [k, v] = kv.split("=", 2);
    const field = $("params-" + side).querySelector(`[data-param="${k}"]`);
    if (field) { field.value = v; field.classList.remove("bad"); }
  }
  showApplicable(side);
}

// Values set from outside (the widget's Python side): the controls follow; with `andAsk`, a request too.
function set(values, andAsk = false) {
  if ("method" in values) showSpec("a", values.method);
  if ("split" in values) {
    state.split = !!values.split;
    $("split").checked = state.split;
    $("side-b").hidden = !state.split;
    if (state.split) showSpec("b", values.split); else state.images.b = null;
  }
  if ("view" in values && values.view !== state.view) {
    state.view = values.view;
    for (const r of root.querySelectorAll('.sl-views input[type="radio"]')) r.checked = r.value === state.view;
    fillScales();
  }
  for (const k of ["azimuth", "elevation", "distance"]) if (k in values && values[k] != null) state[k] = values[k];
  if ("width" in values) state.scene.width = values.width;
  if ("height" in values) state.scene.height = values.height;
  if (andAsk) ask(false);
}

function start(methods, scene) {
  for (const m of methods) state.methods[m.name] = m;
  state.scene = scene;
  for (const name of scene.references) {
    const o = document.createElement("option");
    o.value = o.textContent = name;
    $("reference").appendChild(o);
  }
  state.distance = scene.distance;
  $("scene-name").textContent = `${scene.mesh} · ${scene.triangles} triangles`;
  fillMethodSelect($("method-a"), scene.reference in state.methods ? scene.reference : methods[0].name);
  fillMethodSelect($("method-b"), "binary" in state.methods ? "binary" : methods[methods.length - 1].name);
  paramFields("a");
  paramFields("b");
  for (const f of scene.formats) {
    const o = document.createElement("option");
    o.value = o.textContent = f;
    $("format").appendChild(o);
  }
  fillScales();
  wireControls();
  canvas.width = scene.width;
  canvas.height = scene.height;
}

function status(text) { $("stats").textContent = text; }

return {start, ask, set, status, frame: onFrame, ops: onOps, error: showError, root};
}
