// The page: inputs, the API calls, the playback loop tying the 3D view and the plots together.
import "./style.css";
import { Viewer } from "./viewer.js";
import { Plots } from "./plots.js";

const $ = (id) => document.getElementById(id);
const DEFAULT = { motion: "sj", squat_percent: 100, height_percent: 80 };
const POSE_DELAY_MS = 250;
// The start slider (#squat-range, #squat-number) by motion: the squat jump's start squat, or the
// countermovement jump's dip depth (its lowest BCM on the squat's scale); each keeps its own value.
const START = {
  sj: { key: "squat_percent", min: 80, max: 130, value: 100, label: "Start squat",
        hint: "BCM height, % of the typical squat (lower is deeper)", aria: "Start squat in %",
        height: "% of the maximal jump from that squat" },
  cmj: { key: "depth_percent", min: 80, max: 120, value: 100, label: "Dip depth",
         hint: "the dip's lowest BCM height, % of the typical squat (lower is deeper)", aria: "Dip depth in %",
         height: "% of the maximal countermovement jump to that depth" },
};
const MOTION_NAMES = { sj: "Squat jump", cmj: "Countermovement jump" };

const METRICS = [
  ["flight_height_m", "flight height", (v) => `${v.toFixed(3)} m`],
  ["target_flight_height_m", "target flight height", (v) => `${v.toFixed(3)} m`],
  ["max_flight_height_m", { sj: "maximal flight, this squat", cmj: "maximal flight, this depth" },
   (v) => `${v.toFixed(3)} m`],
  ["apex_bcm_height_m", "apex BCM height", (v) => `${v.toFixed(3)} m`],
  ["start_bcm_height_m", { sj: "start BCM height", cmj: "start BCM height, standing" }, (v) => `${v.toFixed(3)} m`],
  ["lowest_bcm_height_m", "lowest BCM height, in the dip", (v) => `${v.toFixed(3)} m`],
  ["lowest_bcm_percent", "lowest BCM, % of the typical squat", (v) => `${v.toFixed(1)} %`],
  ["depth_percent", "dip depth asked", (v) => `${v} %`],
  ["unloading_grf_bw", "unloading: least vertical GRF in the dip", (v) => `${v.toFixed(2)} BW`],
  ["takeoff_time_s", "take-off", (v) => `${v.toFixed(3)} s`],
  ["pushoff_duration_s", "push-off duration", (v) => `${v.toFixed(3)} s`],
  ["takeoff_vertical_velocity_mps", "take-off velocity", (v) => `${v.toFixed(2)} m/s`],
  ["peak_vertical_grf_bw", "peak vertical GRF", (v) => `${v.toFixed(2)} BW`],
  ["countermovement_m", "countermovement", (v) => `${(100 * v).toFixed(1)} cm`],
  ["force_onset_order", "force onset order", (v) => v.join(" → ")],
  ["refinement_simulations", "refinement simulations", (v) => `${v}`],
  ["form_simulations", "form simulations (maximal jump's flight rotation)", (v) => `${v}`],
  ["touchdown_time_s", "touchdown", (v) => `${v.toFixed(3)} s`],
  ["landing_grf_peaks_bw", "landing GRF peaks, first and highest", (v) => v.map((x) => `${x.toFixed(2)} BW`).join(", ")],
  ["landing_knee_flexion_max_deg", "deepest landing knee flexion", (v) => `${v.toFixed(0)}°`],
  ["rest_time_s", "at rest after touchdown", (v) => `${v.toFixed(2)} s`],
  ["fell", "fell", (v) => (v ? "yes" : "no")],
  ["range_excess_deg", "most past a joint's range", (v) => `${v.toFixed(1)}°`],
];
const DOWNLOADS = [["glb", "GLB (glTF, skinned)"], ["bvh", "BVH"], ["mot", "OpenSim .mot (zip)"],
                   ["csv", "CSV tables (zip)"], ["json", "summary JSON"]];

const state = { jump: null, playing: true, time: 0, speed: 1, loop: true, last: null, poseSeq: 0, jumpSeq: 0 };
const viewer = new Viewer($("viewer"));
const plots = new Plots((t) => { pause(); seek(t); });
window.jumpsim = { viewer, state };   // for the end-to-end test and the curious

function status(text, error = false) {
  $("status").textContent = text;
  $("status").classList.toggle("error", error);
}

function problemText(body, fallback) {
  if (body && Array.isArray(body.detail)) return body.detail.map((d) => d.message ?? d.msg).join("; ");
  if (body && typeof body.detail === "string") return body.detail;
  return fallback;
}

async function api(url, options) {
  const response = await fetch(url, options);
  if (!response.ok) {
    const body = await response.json().catch(() => null);
    throw new Error(problemText(body, `${response.status} ${response.statusText}`));
  }
  return response;
}

function motion() {
  return document.querySelector("input[name=motion]:checked").value;
}

function inputs() {
  const m = motion();
  return { motion: m, [START[m].key]: Number($("squat-number").value), height_percent: Number($("height-number").value),
           landing: $("landing").checked };
}

// A jump's start in words: "Squat 95 %" or "Countermovement jump, depth 95 %".
function startText(v) {
  return v.motion === "cmj" ? `Countermovement jump, depth ${v.depth_percent} %` : `Squat ${v.squat_percent} %`;
}

// The start of a download's name, as the server's: squat95_height90_ or cmj_depth95_height90_.
function fileStem(jump) {
  const start = jump.motion === "cmj" ? `cmj_depth${jump.depth_percent}` : `squat${jump.squat_percent}`;
  return `${start}_height${jump.height_percent}_`;
}

// The motion choice: the start slider becomes the squat's or the dip depth's, with its range and value.
function setMotion(m) {
  const field = $("start-field"), range = $("squat-range"), number = $("squat-number");
  const before = field.dataset.motion;
  if (before !== m && START[before] && number.checkValidity()) START[before].value = Number(number.value);
  const spec = START[m];
  for (const el of [range, number]) { el.min = String(spec.min); el.max = String(spec.max); }
  range.value = String(spec.value);
  number.value = String(spec.value);
  number.setAttribute("aria-label", spec.aria);
  $("start-label").textContent = spec.label;
  $("start-hint").textContent = spec.hint;
  $("height-hint").textContent = spec.height;
  field.dataset.motion = m;
  document.querySelector(`input[name=motion][value=${m}]`).checked = true;
  document.body.dataset.motion = m;
}

// The slider and its numeric field show the same value.
function pairUp(name, onChange) {
  const range = $(`${name}-range`), number = $(`${name}-number`);
  range.addEventListener("input", () => { number.value = range.value; onChange(); });
  number.addEventListener("input", () => { if (number.checkValidity()) { range.value = number.value; onChange(); } });
  number.addEventListener("keydown", (e) => { if (e.key === "Enter") generate(); });
}

function setInputs(v) {
  START[v.motion].value = v[START[v.motion].key];
  setMotion(v.motion);
  $("height-range").value = v.height_percent;
  $("height-number").value = v.height_percent;
}

let poseTimer = null;
function previewPosture() {
  clearTimeout(poseTimer);
  poseTimer = setTimeout(async () => {
    const m = motion(), value = Number($("squat-number").value), seq = ++state.poseSeq;
    if (!$("squat-number").checkValidity()) return;
    const cmj = m === "cmj";
    const query = cmj ? `motion=cmj&depth_percent=${encodeURIComponent(value)}`
                      : `squat_percent=${encodeURIComponent(value)}`;
    note(cmj ? "Start posture of the countermovement jump: standing…"
             : `Start posture at ${value} % squat: solving its static equilibrium…`);
    try {
      const posture = await (await api(`/api/pose?${query}`)).json();
      if (seq !== state.poseSeq) return;            // a newer slider position or a new jump
      pause();
      viewer.showPosture(posture);
      document.body.dataset.preview = cmj ? `cmj ${value}` : String(value);
      const held = `knees flexed ${posture.knee_flexion_deg.toFixed(1)}°, BCM ${posture.bcm_height_m.toFixed(3)} m`;
      note(cmj ? `Start posture: standing (${held}); the dip goes down to a BCM height of `
                 + `${posture.lowest_bcm_height_m.toFixed(3)} m (${value} % depth). Press Generate for the jump.`
               : `Start posture at ${value} % squat: ${held}. Press Generate for the jump.`);
    } catch (err) {
      if (seq === state.poseSeq) note(`Start posture: ${err.message}`);
    }
  }, POSE_DELAY_MS);
}

function note(text) {
  $("viewer-note").hidden = !text;
  $("viewer-note").textContent = text || "";
}

async function generate() {
  const body = inputs(), seq = ++state.jumpSeq;
  state.poseSeq++;                                   // a posture still on its way is not shown
  $("generate").disabled = true;
  document.body.dataset.state = "generating";
  status(body.motion === "cmj"
    ? `Generating the countermovement jump to a ${body.depth_percent} % dip and ${body.height_percent} % height…`
    : `Generating the jump from a ${body.squat_percent} % squat to ${body.height_percent} % height…`);
  const started = performance.now();
  try {
    const jump = await (await api("/api/jumps", { method: "POST", headers: { "Content-Type": "application/json" },
                                                 body: JSON.stringify(body) })).json();
    const [glb, series] = await Promise.all([
      api(jump.files.glb).then((r) => r.arrayBuffer()), api(jump.series).then((r) => r.json())]);
    if (seq !== state.jumpSeq) return;
    await show(jump, glb, series);
    const took = ((performance.now() - started) / 1000).toFixed(1);
    status(`${startText(jump)}, height ${jump.height_percent} %: flight height `
           + `${jump.metrics.flight_height_m.toFixed(3)} m (${jump.cached ? "made before" : "generated"}, ${took} s).`);
    document.body.dataset.state = "ready";
  } catch (err) {
    status(err.message, true);
    document.body.dataset.state = "error";
  } finally {
    if (seq === state.jumpSeq) $("generate").disabled = false;
  }
}

async function show(jump, glb, series) {
  state.jump = jump;
  await viewer.load(glb, series);
  plots.show(series);
  $("scrub").max = String(viewer.duration);
  delete document.body.dataset.preview;
  note("");
  showMetrics(jump);
  showDownloads(jump);
  state.time = 0;
  play();
}

function showMetrics(jump) {
  const dl = $("metrics");
  dl.replaceChildren();
  for (const [key, label, format] of METRICS) {
    const v = jump.metrics[key];
    if (v == null) continue;
    const dt = document.createElement("dt"), dd = document.createElement("dd");
    dt.textContent = typeof label === "string" ? label : label[jump.motion ?? "sj"];
    dd.textContent = format(v);
    dd.dataset.metric = key;
    dl.append(dt, dd);
  }
}

function showDownloads(jump) {
  const ul = $("downloads");
  ul.replaceChildren(...DOWNLOADS.map(([fmt, label]) => {
    const li = document.createElement("li"), a = document.createElement("a");
    a.href = jump.files[fmt];
    a.textContent = label;
    a.download = "";
    a.dataset.format = fmt;
    li.append(a);
    return li;
  }));
  $("mp4-status").textContent = "";
}

async function renderMp4() {
  const jump = state.jump;
  if (!jump) return;
  $("render-mp4").disabled = true;
  $("mp4-status").classList.remove("error");
  $("mp4-status").textContent = "Rendering the video…";
  try {
    const blob = await (await api(jump.files.mp4)).blob();
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = `${fileStem(jump)}jump.mp4`;
    a.textContent = "MP4 video";
    $("mp4-status").replaceChildren("Ready: ", a);
    a.click();
  } catch (err) {
    $("mp4-status").textContent = err.message;
    $("mp4-status").classList.add("error");
  } finally {
    $("render-mp4").disabled = false;
  }
}

function seek(t) {
  state.time = Math.min(Math.max(t, 0), viewer.duration || 0);
  viewer.setTime(state.time);
  plots.setTime(state.time);
  $("scrub").value = String(state.time);
  $("clock").textContent = `${state.time.toFixed(3)} s`;
}

function play() {
  if (!state.jump) return;
  if (state.time >= viewer.duration) state.time = 0;
  state.playing = true;
  state.last = null;
  $("play").textContent = "Pause";
  document.body.dataset.playing = "true";
}

function pause() {
  state.playing = false;
  $("play").textContent = "Play";
  document.body.dataset.playing = "false";
}

function tick(now) {
  if (state.playing && state.jump) {
    const dt = state.last == null ? 0 : (now - state.last) / 1000;
    let t = state.time + dt * state.speed;
    if (t > viewer.duration) {
      if (state.loop) t %= viewer.duration;
      else { t = viewer.duration; pause(); }
    }
    seek(t);
  }
  state.last = now;
  requestAnimationFrame(tick);
}

pairUp("squat", previewPosture);
for (const radio of document.querySelectorAll("input[name=motion]")) {
  radio.addEventListener("change", () => { setMotion(radio.value); previewPosture(); });
}
pairUp("height", () => {});
$("generate").addEventListener("click", generate);
$("play").addEventListener("click", () => (state.playing ? pause() : play()));
$("scrub").addEventListener("input", () => { pause(); seek(Number($("scrub").value)); });
$("speed").addEventListener("change", () => { state.speed = Number($("speed").value); });
$("loop").addEventListener("change", () => { state.loop = $("loop").checked; });
$("render-mp4").addEventListener("click", renderMp4);
window.addEventListener("resize", () => plots.resize());

setInputs(DEFAULT);
requestAnimationFrame(tick);
generate();
