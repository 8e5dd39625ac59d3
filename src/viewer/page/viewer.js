// The meshhaze viewer page: the camera under the mouse, progressive frames from /render
// (a small preview, the full frame, then more samples while the view stays still),
// the relight form, downloads. Everything it shows comes from this page's own server.
"use strict";

const $ = (id) => document.getElementById(id);

// What the page has done, for people and for tests: the frames shown, the last frame's
// kind and camera, the latency of the last move.
const mh = (window.meshhaze = {
  camera: null,
  limits: { max_side: 8192, max_spp: 4096, max_samples: 2 ** 31, legend_heights: [64, 4096] },
  served: null,
  frames: 0,
  last: null,
  generation: 0,
  timings: {},
  errors: 0,
});

// Vector helpers on [x, y, z] arrays.
const add = (a, b) => a.map((v, i) => v + b[i]);
const sub = (a, b) => a.map((v, i) => v - b[i]);
const scale = (a, s) => a.map((v) => v * s);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);
const unit = (a) => scale(a, 1 / norm(a));
// Rodrigues' rotation of v about the unit axis k by angle t.
const rotate = (v, k, t) =>
  add(add(scale(v, Math.cos(t)), scale(cross(k, v), Math.sin(t))), scale(k, dot(k, v) * (1 - Math.cos(t))));

const params = { width: 512, height: 512, spp: 1, kappa_render: "1", exposure: null, tonemap: "clip", legend: false };
let lastEv = null;

function readParams() {
  const int = (id, lo, hi, fallback) => {
    const v = parseInt($(id).value, 10);
    return Number.isFinite(v) ? Math.min(hi, Math.max(lo, v)) : fallback;
  };
  params.width = int("width", 1, mh.limits.max_side, params.width);
  params.height = int("height", 1, mh.limits.max_side, params.height);
  params.spp = int("spp", 1, mh.limits.max_spp, params.spp);
  params.kappa_render = $("kappa_render").value.trim() || params.kappa_render;
  const ev = parseFloat($("exposure").value);
  params.exposure = $("auto_exposure").checked || !Number.isFinite(ev) ? null : ev;
  params.tonemap = $("tonemap").value;
  params.legend = $("legend").checked;
}

function showParams() {
  $("width").value = params.width;
  $("height").value = params.height;
  $("spp").value = params.spp;
  $("kappa_render").value = params.kappa_render;
  $("auto_exposure").checked = params.exposure === null;
  $("exposure").value = params.exposure === null ? (lastEv ?? 0).toFixed(2) : params.exposure;
  $("tonemap").value = params.tonemap;
  $("legend").checked = params.legend;
}

// The query of a view: the camera, a size divided by `div`, `spp` samples.
function viewQuery(div, spp, exposure) {
  const c = mh.camera;
  const q = new URLSearchParams();
  q.set("camera_position", c.camera_position.join(","));
  q.set("focal_point", c.focal_point.join(","));
  q.set("view_up", c.view_up.join(","));
  q.set("view_angle", String(c.view_angle));
  q.set("parallel_scale", c.parallel_scale === null ? "none" : String(c.parallel_scale));
  q.set("size", `${Math.max(1, Math.round(params.width / div))}x${Math.max(1, Math.round(params.height / div))}`);
  q.set("spp", String(spp));
  q.set("kappa_render", params.kappa_render);
  q.set("exposure", exposure === null || exposure === undefined ? "auto" : String(exposure));
  q.set("tonemap", params.tonemap);
  q.set("legend", params.legend ? "1" : "0");
  return q;
}

// Pass 2's seconds per pixel and sample, from the last full or refined frame.
let costPerSample = null;

// The preview's size divisor: a preview of about 40 ms of pass 2 by the last full frame's
// cost (a quarter of each side before one was measured), from 2 to 16.
function previewDivisor() {
  if (!costPerSample) return 4;
  const pixels = 0.04 / costPerSample;
  return Math.min(16, Math.max(2, Math.ceil(Math.sqrt((params.width * params.height) / pixels))));
}

// The frames of one view, coarse to fine.
function stages() {
  const { max_spp: maxSpp, max_samples: maxSamples } = mh.limits;
  const list = [{ kind: "preview", div: previewDivisor(), spp: 1 }, { kind: "full", div: 1, spp: params.spp }];
  for (const k of [4, 16]) {
    const spp = params.spp * k;
    if (spp <= maxSpp && params.width * params.height * spp <= maxSamples) list.push({ kind: "refined", div: 1, spp });
  }
  return list;
}

let serial = 0;
let busy = false;
// The request in flight: its stage and how to abort it.
let inFlight = null;

// The view changed: render it again from the preview. A full or refined frame of the old
// view in flight is dropped at once (the server stops it when the new request arrives); a
// preview in flight is let finish, so that a continuous drag still shows frames.
function viewChanged() {
  serial += 1;
  mh.movedAt = performance.now();
  mh.timings = {};
  updateLinks();
  if (!busy) run();
  else if (inFlight && inFlight.stage.kind !== "preview") inFlight.controller.abort();
}

async function run() {
  busy = true;
  try {
    let mine = serial;
    let list = stages();
    let i = 0;
    while (i < list.length || mine !== serial) {
      if (mine !== serial) {
        // The view moved: start again from its preview.
        mine = serial;
        list = stages();
        i = 0;
      }
      const stage = list[i];
      // Previews keep the last full frame's exposure, so that a move does not flicker.
      const exposure = params.exposure ?? (stage.kind === "preview" ? lastEv : null);
      const q = viewQuery(stage.div, stage.spp, exposure);
      stage.camera = JSON.parse(JSON.stringify(mh.camera));
      inFlight = { stage, controller: new AbortController() };
      let response;
      try {
        response = await fetch("/render?" + q.toString(), { cache: "no-store", signal: inFlight.controller.signal });
      } catch (e) {
        if (e.name === "AbortError") continue;
        throw e;
      } finally {
        inFlight = null;
      }
      if (response.status === 503) {
        // Superseded by another client of this viewer (a download, another tab): the same
        // frame again in a moment, unless the view moves on.
        await new Promise((r) => setTimeout(r, 150));
        continue;
      }
      if (!response.ok) {
        showError(`${response.status}: ${await response.text()}`);
        mh.errors += 1;
        return;
      }
      const blob = await response.blob();
      // A full frame of a view left behind is dropped; a preview is shown all the same, so
      // that a continuous drag shows frames.
      if (mine !== serial && stage.kind !== "preview") continue;
      stage.generation = parseInt(response.headers.get("X-Meshhaze-Generation"), 10);
      const ev = parseFloat(response.headers.get("X-Meshhaze-Exposure"));
      if (stage.kind !== "preview" && Number.isFinite(ev)) {
        lastEv = ev;
        if (params.exposure === null) $("exposure").value = ev.toFixed(2);
      }
      const seconds = parseFloat(response.headers.get("X-Meshhaze-Pass2-Seconds"));
      if (stage.kind !== "preview" && seconds > 0) {
        costPerSample = seconds / (params.width * params.height * stage.spp);
      }
      await show(blob, stage, seconds, mine === serial);
      i += 1;
    }
  } catch (e) {
    showError(String(e));
  } finally {
    busy = false;
  }
}

// Shows a frame; `current`: of the view now asked for (a stale preview is shown, but its
// latency is not the current move's).
function show(blob, stage, seconds, current) {
  return new Promise((resolve) => {
    const img = $("frame");
    const url = URL.createObjectURL(blob);
    img.onload = () => {
      const old = img.dataset.url;
      img.dataset.url = url;
      if (old) URL.revokeObjectURL(old);
      img.style.width = `${params.width}px`;
      mh.frames += 1;
      mh.last = { kind: stage.kind, spp: stage.spp, div: stage.div, generation: stage.generation,
                  width: img.naturalWidth, height: img.naturalHeight,
                  camera: stage.camera };
      const since = Math.round(performance.now() - mh.movedAt);
      if (current && !(stage.kind in mh.timings)) mh.timings[stage.kind] = since;
      const parts = Object.entries(mh.timings).map(([k, ms]) => `${k} ${ms} ms`);
      $("timings").textContent = `${parts.join(" · ")} after the move; last frame ${stage.spp} spp, pass 2 ${
        Number.isFinite(seconds) ? seconds.toFixed(3) : "?"} s`;
      hideError();
      resolve();
    };
    img.onerror = () => {
      URL.revokeObjectURL(url);
      resolve();
    };
    img.src = url;
  });
}

function showError(text) {
  $("error").textContent = text;
  $("error").hidden = false;
}
function hideError() {
  $("error").hidden = true;
}

// Camera moves.
function pixelSize() {
  const c = mh.camera;
  const shown = $("frame").clientHeight || params.height;
  const extent = c.parallel_scale !== null
    ? 2 * c.parallel_scale
    : 2 * norm(sub(c.camera_position, c.focal_point)) * Math.tan((c.view_angle * Math.PI) / 360);
  return extent / shown;
}

// The view-up made perpendicular to the view direction (a served camera may be tilted).
function trueUp(c) {
  const f = unit(sub(c.focal_point, c.camera_position));
  const up = c.view_up;
  return unit(sub(up, scale(f, dot(f, up))));
}

// As VTK's trackball camera: a drag to the right turns the camera left about view-up, a
// drag down raises it; both about the focal point, keeping its distance.
function orbit(dx, dy) {
  const c = mh.camera;
  const shown = $("frame").clientHeight || params.height;
  const up = trueUp(c);
  const offset = sub(c.camera_position, c.focal_point);
  const right = unit(cross(scale(offset, -1), up));
  const azimuth = (-dx * Math.PI) / shown;
  const elevation = (-dy * Math.PI) / shown;
  const turned = rotate(offset, up, azimuth);
  const axis = rotate(right, up, azimuth);
  c.camera_position = add(c.focal_point, rotate(turned, axis, elevation));
  c.view_up = unit(rotate(up, axis, elevation));
}

function pan(dx, dy) {
  const c = mh.camera;
  const up = trueUp(c);
  const right = unit(cross(sub(c.focal_point, c.camera_position), up));
  const s = pixelSize();
  const move = add(scale(right, -dx * s), scale(up, dy * s));
  c.camera_position = add(c.camera_position, move);
  c.focal_point = add(c.focal_point, move);
}

function zoom(factor) {
  const c = mh.camera;
  if (c.parallel_scale !== null) {
    c.parallel_scale *= factor;
  } else {
    c.camera_position = add(c.focal_point, scale(sub(c.camera_position, c.focal_point), factor));
  }
}

// ParaView's "set view direction to +X" and the others: look along the axis, at the same
// distance from the focal point.
function axisView(axis) {
  const c = mh.camera;
  const d = norm(sub(c.camera_position, c.focal_point));
  const sign = axis[0] === "-" ? -1 : 1;
  const dir = { x: [1, 0, 0], y: [0, 1, 0], z: [0, 0, 1] }[axis[1]];
  c.camera_position = sub(c.focal_point, scale(dir, sign * d));
  c.view_up = axis[1] === "z" ? [0, 1, 0] : [0, 0, 1];
  viewChanged();
}

function resetView() {
  mh.camera = JSON.parse(JSON.stringify(mh.served));
  viewChanged();
}

let drag = null;
const frame = $("frame");
frame.addEventListener("pointerdown", (e) => {
  if (!mh.camera) return;
  drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey };
  frame.setPointerCapture(e.pointerId);
  frame.classList.add("dragging");
});
frame.addEventListener("pointermove", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x;
  const dy = e.clientY - drag.y;
  if (dx === 0 && dy === 0) return;
  drag.x = e.clientX;
  drag.y = e.clientY;
  if (drag.pan || e.shiftKey) pan(dx, dy);
  else orbit(dx, dy);
  viewChanged();
});
const endDrag = () => {
  drag = null;
  frame.classList.remove("dragging");
};
frame.addEventListener("pointerup", endDrag);
frame.addEventListener("pointercancel", endDrag);
frame.addEventListener("wheel", (e) => {
  if (!mh.camera) return;
  e.preventDefault();
  zoom(Math.pow(1.1, Math.sign(e.deltaY) * Math.min(5, Math.abs(e.deltaY) / 50 || 1)));
  viewChanged();
}, { passive: false });

for (const b of document.querySelectorAll("#axes [data-axis]")) {
  b.addEventListener("click", () => mh.camera && axisView(b.dataset.axis));
}
$("reset").addEventListener("click", () => mh.served && resetView());
document.addEventListener("keydown", (e) => {
  if (!mh.camera || e.target.closest("input, textarea, select")) return;
  const k = e.key;
  if ("xyzXYZ".includes(k) && k.length === 1) axisView((k === k.toLowerCase() ? "+" : "-") + k.toLowerCase());
  else if (k === "r") resetView();
});

for (const id of ["width", "height", "spp", "kappa_render", "exposure", "tonemap", "legend", "auto_exposure"]) {
  $(id).addEventListener("change", () => {
    if (id === "exposure") $("auto_exposure").checked = false;
    readParams();
    viewChanged();
  });
}

function updateLinks() {
  if (!mh.camera) return;
  const q = viewQuery(1, params.spp, params.exposure);
  $("get-png").href = "/download?" + q + "&format=png";
  $("get-exr").href = "/download?" + q + "&format=exr";
  $("get-scene").href = "/scene?" + q;
  $("get-camera").href = "/camera.pvcc?" + q;
  const [lo, hi] = mh.limits.legend_heights;
  $("get-legend").href = `/legend.png?height=${Math.min(hi, Math.max(lo, params.height))}`;
}

// Relight: the form's fields that differ from the served scene's, and the free entries, as
// scene-file TOML; a new pass 1.
const RELIGHT_FIELDS = ["colormap", "sigma", "kappa", "phase", "rays"];
let relightServed = {};

// One field as a TOML entry, or null where its text is not a value of that entry.
function tomlEntry(id, text) {
  if (id === "colormap" || id === "phase") return `${id} = ${JSON.stringify(text)}`;
  const numbers = text.split(",").map((x) => Number(x.trim()));
  if (numbers.some((x) => !Number.isFinite(x))) return null;
  if (id === "rays") return numbers.length === 1 && Number.isInteger(numbers[0]) ? `rays = ${numbers[0]}` : null;
  if (numbers.length === 1) return `${id} = ${numbers[0]}`;
  if (id === "kappa" && numbers.length === 3) return `kappa = [${numbers.join(", ")}]`;
  return null;
}

$("relight").addEventListener("click", async () => {
  const lines = [];
  for (const id of RELIGHT_FIELDS) {
    const text = $(id).value.trim();
    if (text === "" || text === relightServed[id]) continue;
    const entry = tomlEntry(id, text);
    if (entry === null) {
      showError(`${id} = ${text}: not a value of ${id}`);
      return;
    }
    lines.push(entry);
  }
  const body = lines.join("\n") + "\n" + $("extra").value;
  try {
    const response = await fetch("/relight", { method: "POST", body, headers: { "Content-Type": "application/toml" } });
    if (!response.ok) {
      showError(`relight refused: ${await response.text()}`);
      return;
    }
  } catch (e) {
    showError(`relight: ${e}`);
    return;
  }
  hideError();
  poll();
});

// /status: the illumination's progress; a new illumination renders the view again. One
// polling loop at a time.
let polling = false;
function poll() {
  if (polling) return;
  polling = true;
  pollOnce();
}

async function pollOnce() {
  let status;
  try {
    status = await (await fetch("/status", { cache: "no-store" })).json();
  } catch (e) {
    $("status").textContent = "the viewer does not answer";
    setTimeout(pollOnce, 1000);
    return;
  }
  mh.limits = status.limits;
  for (const id of ["width", "height"]) $(id).max = status.limits.max_side;
  $("spp").max = status.limits.max_spp;
  if (mh.frames === 0) {
    // Until the first frame, the image's place has the served size.
    $("frame").style.width = `${status.view.size[0]}px`;
    $("frame").style.aspectRatio = `${status.view.size[0]} / ${status.view.size[1]}`;
  }
  $("array").textContent = status.array;
  const busyBox = $("busy");
  if (status.state === "illuminating") {
    busyBox.hidden = false;
    const fraction = status.total > 0 ? status.done / status.total : 0;
    $("busy-text").textContent = status.total > 0 ? `${status.stage} ${(100 * fraction).toFixed(0)} %` : status.stage;
    $("busy-bar").value = fraction;
    $("status").textContent = "illuminating";
    setTimeout(pollOnce, 200);
    return;
  }
  polling = false;
  busyBox.hidden = true;
  if (status.state === "failed") {
    showError(`relight failed: ${status.message}`);
  }
  $("status").textContent = `illumination ${status.generation} ready (${status.seconds.toFixed(2)} s)`;
  if (status.generation !== mh.generation) {
    const first = mh.generation === 0;
    mh.generation = status.generation;
    mh.served = status.view;
    const r = status.relight;
    for (const id of ["colormap", "sigma", "phase", "rays"]) $(id).value = r[id] ?? "";
    $("kappa").value = r.kappa ? (r.kappa.every((k) => k === r.kappa[0]) ? r.kappa[0] : r.kappa.join(",")) : "";
    for (const id of RELIGHT_FIELDS) relightServed[id] = $(id).value.trim();
    if (first) {
      const v = status.view;
      mh.camera = JSON.parse(JSON.stringify(v));
      Object.assign(params, {
        width: v.size[0], height: v.size[1], spp: v.spp,
        kappa_render: v.kappa_render.every((k) => k === v.kappa_render[0]) ? String(v.kappa_render[0]) : v.kappa_render.join(","),
        exposure: v.exposure, tonemap: v.tonemap, legend: v.legend,
      });
      showParams();
    }
    viewChanged();
  }
}

poll();
