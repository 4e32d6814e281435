// foothold replay page: decodes the MCAP recording embedded in the page (base64, in the
// <script id="foothold-recording"> element), then shows the robot in 3D, a timeline and the
// paper's Figs. 6-8. Test hook: window.foothold (see README.md).
import "uplot/dist/uPlot.min.css";
import "./style.css";
import { base64ToBytes, loadRecording, sampleAt } from "./recording.js";
import { ROBOT_COLOR, SceneView } from "./scene.js";
import { Plots } from "./plots.js";

const $ = (id) => document.getElementById(id);
const nextFrame = () => new Promise((resolve) => requestAnimationFrame(() => resolve()));
const PHASES = ["double support", "right support", "left support"];   // idl/walking.idl SupportPhase
const MODES = ["support", "swing", "landing"];

let resolveReady, rejectReady;
const hook = {
  ready: new Promise((res, rej) => ((resolveReady = res), (rejectReady = rej))),
  robotColor: ROBOT_COLOR.slice(),
  duration: NaN,
  startTime: NaN,
  endTime: NaN,
  warnings: [],
  error: null,
  time: () => NaN,
  seek: () => Promise.reject(new Error("the recording is not loaded")),
  setFollow: () => {},
  play: () => {},
  pause: () => {},
};
hook.ready.catch(() => {}); // a failure is shown in the page; the test hook rejects
window.foothold = hook;

const warned = new Set();
function warn(message) {
  if (warned.has(message)) return;
  warned.add(message);
  hook.warnings.push(message);
  console.warn(`foothold viewer: ${message}`);
  const li = document.createElement("li");
  li.textContent = message;
  $("notices").hidden = false;
  $("notices-list").appendChild(li);
}

function showError(message) {
  hook.error = message;
  const box = $("error");
  box.hidden = false;
  $("error-text").textContent = message;
  $("app").classList.add("failed");
  console.error(`foothold viewer: ${message}`);
}

function formatTime(t) {
  return Number.isFinite(t) ? t.toFixed(3) : "-";
}

async function main() {
  const element = $("foothold-recording");
  const text = element ? element.textContent.trim() : "";
  if (!element || text.startsWith("@@") || text === "")
    throw new Error("this page holds no recording: it is the viewer template (foothold view FILE.mcap -o FILE.html embeds one)");
  $("status").textContent = "decoding the recording...";
  await nextFrame(); // let the status show
  const bytes = base64ToBytes(text);
  element.textContent = ""; // frees the base64 text
  const rec = loadRecording(bytes, warn);
  const rs = rec.robotState;
  const start = rs.times[0], end = rs.times[rs.n - 1];
  const period = Number(rec.deployment.period) || (rs.n > 1 ? (end - start) / (rs.n - 1) : 0.001);

  document.title = `${rec.title} - foothold replay`;
  $("title").textContent = rec.title;
  const d = rec.deployment;
  $("subtitle").textContent = [d.name && `deployment ${d.name}`, d.mode, d.period && `period ${d.period} s`, `${rs.n} robot states, ${formatTime(end - start)} s`, rec.channelCount && `${rec.channelCount} channels`]
    .filter(Boolean)
    .join(" \u00b7 ");

  let view = null;
  try {
    view = new SceneView($("view3d-canvas"), rec, warn);
  } catch (e) {
    warn(`the 3D view cannot start (${e.message}): plots only`);
    $("view3d-canvas").textContent = "3D view unavailable: WebGL cannot start in this browser.";
  }
  const plots = new Plots($("plots"), rec, (t) => seek(t));

  // ----- timeline
  const slider = $("slider"), jump = $("jump"), playButton = $("play"), speedSelect = $("speed"), follow = $("follow");
  slider.min = String(start);
  slider.max = String(end);
  slider.step = String(period || "any");
  jump.min = String(start);
  jump.max = String(end);
  jump.step = "any";
  $("time-end").textContent = formatTime(end);
  let time = start, playing = false, lastFrame = 0;

  function info(t) {
    const lines = [];
    const i = sampleAt(rs.times, t);
    lines.push(`t ${formatTime(t)} s`);
    const ws = rec.walkingStatus, wr = rec.walkingReference, cs = rec.contactSet;
    if (wr) {
      const j = sampleAt(wr.times, t);
      lines.push(`phase ${PHASES[wr.phase[j]] ?? wr.phase[j]}, ${wr.steps[j].length} planned steps`);
    }
    if (ws) {
      const j = sampleAt(ws.times, t);
      const L = ws.feet.left, R = ws.feet.right;
      lines.push(`left ${MODES[L.mode[j]] ?? L.mode[j]} (${L.contactPoints[j]}), right ${MODES[R.mode[j]] ?? R.mode[j]} (${R.contactPoints[j]})`);
      const ex = ws.comMeasured[3 * j] - ws.comReference[3 * j], ey = ws.comMeasured[3 * j + 1] - ws.comReference[3 * j + 1];
      lines.push(`steps ${ws.steps[j]}, CoM error ${(1000 * Math.hypot(ex, ey)).toFixed(1)} mm${ws.walking[j] ? "" : " (standing)"}`);
    }
    if (cs && t >= cs.times[0]) {
      const j = sampleAt(cs.times, t);
      lines.push(`${cs.offsets[j + 1] - cs.offsets[j]} contact points`);
    }
    const nf = rs.frames.length;
    const fz = rs.frames.map((f, k) => `${f} ${rs.force[(i * nf + k) * 3 + 2].toFixed(0)} N`);
    if (fz.length) lines.push(`Fz ${fz.join(", ")}`);
    $("info").textContent = lines.join("\n");
  }

  function setTime(t) {
    time = Math.min(end, Math.max(start, Number.isFinite(t) ? t : start));
    if (view) {
      view.setTime(time);
      view.render();
    }
    plots.setTime(time);
    slider.value = String(time);
    $("time").textContent = formatTime(time);
    if (document.activeElement !== jump) jump.value = time.toFixed(3);
    info(time);
  }
  async function seek(t) {
    setTime(Number(t));
    await nextFrame();
    await nextFrame();
    return time;
  }
  function setPlaying(on) {
    playing = on;
    playButton.textContent = on ? "\u275a\u275a" : "\u25b6";
    playButton.title = on ? "pause (space)" : "play (space)";
    if (on) {
      if (time >= end) setTime(start);
      lastFrame = performance.now();
      requestAnimationFrame(loop);
    }
  }
  function loop(now) {
    if (!playing) return;
    const dt = Math.min(0.1, (now - lastFrame) / 1000);
    lastFrame = now;
    setTime(time + dt * Number(speedSelect.value));
    if (time >= end) setPlaying(false);
    else requestAnimationFrame(loop);
  }

  playButton.addEventListener("click", () => setPlaying(!playing));
  slider.addEventListener("input", () => setTime(Number(slider.value)));
  const go = () => {
    const v = Number(jump.value);
    if (jump.value.trim() !== "" && Number.isFinite(v)) setTime(v);
  };
  $("go").addEventListener("click", go);
  jump.addEventListener("keydown", (e) => e.key === "Enter" && go());
  follow.addEventListener("change", () => view?.setFollow(follow.checked));
  window.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== "range" && e.target.type !== "checkbox") return;
    if (e.target instanceof HTMLSelectElement) return;
    // arrows: the next / previous robot_state sample; with shift: 1 s
    const i = sampleAt(rs.times, time);
    if (e.key === " ") setPlaying(!playing);
    else if (e.key === "ArrowRight") setTime(e.shiftKey ? time + 1 : rs.times[Math.min(rs.n - 1, i + 1)]);
    else if (e.key === "ArrowLeft") setTime(e.shiftKey ? time - 1 : time > rs.times[i] + 1e-9 ? rs.times[i] : rs.times[Math.max(0, i - 1)]);
    else if (e.key === "Home") setTime(start);
    else if (e.key === "End") setTime(end);
    else return;
    e.preventDefault();
  });

  Object.assign(hook, {
    duration: end - start,
    startTime: start,
    endTime: end,
    time: () => time,
    seek,
    setFollow: (on) => {
      follow.checked = !!on;
      view?.setFollow(!!on);
    },
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
  });
  $("status").textContent = "";
  $("app").classList.add("loaded");
  setTime(start);
  await nextFrame();
  await nextFrame();
}

main().then(
  () => resolveReady(),
  (e) => {
    const message = e instanceof Error ? e.message : String(e);
    showError(message);
    $("status").textContent = "";
    rejectReady(new Error(message));
  },
);
