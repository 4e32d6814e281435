// The paper's Figs. 6-8 (Ramos et al. 2012) from the recording, as uPlot plots: the CoM in the
// ground plane (y against x) and each foot's x, y, z against time, measured (solid blue) and
// reference (dashed red); shaded: the foot is off the ground (swing, and landing darker). A
// vertical cursor follows the timeline; a click on a plot seeks there.
import uPlot from "uplot";
import { sampleAt } from "./recording.js";

const BLUE = "#1f5fbf", RED = "#d62728";
const SWING = "rgba(120, 130, 150, 0.16)", LANDING = "rgba(230, 150, 40, 0.22)";
const FOOT_PLOT_HEIGHT = 170;

/** Intervals [t0, t1, kind] where kind = 1 swing, 2 landing, from per-sample modes. */
function offGroundIntervals(times, mode) {
  const out = [];
  let start = -1, kind = 0;
  for (let i = 0; i <= times.length; i++) {
    const m = i < times.length ? mode[i] : 0;
    if (m !== kind) {
      if (kind !== 0) out.push([times[start], times[i] ?? times[times.length - 1], kind]);
      start = i;
      kind = m;
    }
  }
  return out;
}

/** y range of a foot plot: the data with 10 % margins, at least 2 cm tall. */
function footRange(u, min, max) {
  if (!Number.isFinite(min) || !Number.isFinite(max)) return [0, 1];
  const [lo, hi] = uPlot.rangeNum(min, max, 0.1, true);
  if (hi - lo >= 0.02) return [lo, hi];
  const c = (min + max) / 2;
  return [c - 0.01, c + 0.01];
}

/** Component k of n 3-vectors; non-finite values (a fall, a solver failure) become gaps. */
const column = (arr, k, n) => {
  const out = new Float64Array(n);
  let finite = true;
  for (let i = 0; i < n; i++) finite = Number.isFinite((out[i] = arr[3 * i + k])) && finite;
  return finite ? out : Array.from(out, (v) => (Number.isFinite(v) ? v : null));
};

/** Click (not a drag) on the plot area: calls fn(event). */
function onClick(el, fn) {
  let down = null;
  el.addEventListener("mousedown", (e) => (down = [e.clientX, e.clientY]));
  el.addEventListener("mouseup", (e) => {
    if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) < 4) fn(e);
    down = null;
  });
}

export class Plots {
  constructor(container, rec, seek) {
    this.container = container;
    this.seek = seek;
    this.plots = [];
    this.timePlots = [];
    const ws = rec.walkingStatus, wr = rec.walkingReference;
    if (!ws && !wr) {
      container.innerHTML = '<p class="muted">No walking_status or walking_reference in this recording: no CoM or foot plots.</p>';
      return;
    }
    const src = ws
      ? {
          times: ws.times,
          com: [ws.comMeasured, ws.comReference],
          feet: { right: [ws.feet.right.measured, ws.feet.right.reference], left: [ws.feet.left.measured, ws.feet.left.reference] },
          shading: { right: offGroundIntervals(ws.times, ws.feet.right.mode), left: offGroundIntervals(ws.times, ws.feet.left.mode) },
          note: "walking_status",
        }
      : {
          times: wr.times,
          com: [null, wr.com],
          feet: { right: [null, wr.feet.right], left: [null, wr.feet.left] },
          // SUPPORT_RIGHT (1): the left foot swings; SUPPORT_LEFT (2): the right foot swings.
          shading: {
            right: offGroundIntervals(wr.times, Uint8Array.from(wr.phase, (p) => (p === 2 ? 1 : 0))),
            left: offGroundIntervals(wr.times, Uint8Array.from(wr.phase, (p) => (p === 1 ? 1 : 0))),
          },
          note: "walking_reference only: no measured values",
        };
    this.src = src;
    const n = src.times.length;
    container.innerHTML = `
      <div class="figure" id="fig6"><h3>Fig. 6 &mdash; CoM in the ground plane</h3><div class="plot"></div></div>
      <div class="figure-row">
        <div class="figure" id="fig7"><h3>Fig. 7 &mdash; right foot</h3><div class="plot"></div><div class="plot"></div><div class="plot"></div></div>
        <div class="figure" id="fig8"><h3>Fig. 8 &mdash; left foot</h3><div class="plot"></div><div class="plot"></div><div class="plot"></div></div>
      </div>
      <p class="muted legend-note"><span class="swatch" style="background:${BLUE}"></span>measured
        <span class="swatch dashed" style="border-color:${RED}"></span>reference
        <span class="swatch" style="background:${SWING.replace("0.16", "0.5")}"></span>foot in swing
        <span class="swatch" style="background:${LANDING.replace("0.22", "0.6")}"></span>landing
        &mdash; from ${src.note}. Drag to zoom, double-click to unzoom, click to seek.</p>`;

    // Fig. 6: CoM y against x.
    {
      const el = container.querySelector("#fig6 .plot");
      const data = [null];
      const series = [{}];
      const [measured, reference] = src.com;
      const facets = [{ scale: "x", auto: true }, { scale: "y", auto: true }];
      if (measured) {
        data.push([column(measured, 0, n), column(measured, 1, n)]);
        series.push({ label: "CoM measured", stroke: BLUE, width: 1.5, facets, points: { show: false }, paths: uPlot.paths.linear() });
      }
      data.push([column(reference, 0, n), column(reference, 1, n)]);
      series.push({ label: "CoM reference", stroke: RED, width: 1.5, dash: [6, 4], facets, points: { show: false }, paths: uPlot.paths.linear() });
      const u = new uPlot(
        {
          mode: 2,
          width: this.width(el),
          height: 260,
          legend: { show: false },
          cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false }, x: false, y: false },
          scales: { x: { time: false }, y: {} },
          axes: [{ label: "x (m)", size: 40 }, { label: "y (m)", size: 60 }],
          series,
        },
        data,
        el,
      );
      const dots = [measured ? this.marker(u, BLUE) : null, this.marker(u, RED)];
      this.com = { u, data, dots, measured, reference };
      onClick(u.over, (e) => {
        // the sample whose CoM is nearest to the click, in pixels
        const xy = data[1];
        let best = 0, bestD = Infinity;
        for (let i = 0; i < n; i++) {
          const d = Math.hypot(u.valToPos(xy[0][i], "x") - e.offsetX, u.valToPos(xy[1][i], "y") - e.offsetY);
          if (d < bestD) (bestD = d), (best = i);
        }
        this.seek(src.times[best]);
      });
      this.plots.push(u);
    }

    // Figs. 7 and 8: each foot's x, y, z against time.
    for (const [fig, side] of [["#fig7", "right"], ["#fig8", "left"]]) {
      const els = container.querySelectorAll(`${fig} .plot`);
      const [measured, reference] = src.feet[side];
      const shading = src.shading[side];
      ["x", "y", "z"].forEach((axis, k) => {
        const data = [src.times];
        const series = [{ label: "t (s)", value: (u, v) => (v == null ? "-" : v.toFixed(3)) }];
        const fmt = (u, v) => (v == null ? "-" : v.toFixed(4));
        if (measured) {
          data.push(column(measured, k, n));
          series.push({ label: "measured", stroke: BLUE, width: 1.5, value: fmt });
        }
        data.push(column(reference, k, n));
        series.push({ label: "reference", stroke: RED, width: 1.5, dash: [6, 4], value: fmt });
        const u = new uPlot(
          {
            width: this.width(els[k]),
            height: FOOT_PLOT_HEIGHT,
            title: undefined,
            legend: { show: true, live: true },
            cursor: { sync: { key: "foothold-feet", setSeries: false }, drag: { x: true, y: false } },
            scales: { x: { time: false }, y: { range: footRange } },
            axes: [{ label: k === 2 ? "t (s)" : undefined, size: k === 2 ? 44 : 30 }, { label: `${side} foot ${axis} (m)`, size: 64 }],
            series,
            hooks: {
              drawClear: [
                (u) => {
                  const ctx = u.ctx, { left, top, width, height } = u.bbox;
                  ctx.save();
                  ctx.beginPath();
                  ctx.rect(left, top, width, height);
                  ctx.clip();
                  for (const [t0, t1, kind] of shading) {
                    const x0 = u.valToPos(t0, "x", true), x1 = u.valToPos(t1, "x", true);
                    ctx.fillStyle = kind === 2 ? LANDING : SWING;
                    ctx.fillRect(x0, top, Math.max(1, x1 - x0), height);
                  }
                  ctx.restore();
                },
              ],
              setScale: [(u, key) => key === "x" && this.placeCursor(u)],
            },
          },
          data,
          els[k],
        );
        const line = document.createElement("div");
        line.className = "time-cursor";
        u.over.appendChild(line);
        u.timeCursor = line;
        onClick(u.over, (e) => this.seek(u.posToVal(e.offsetX, "x")));
        this.plots.push(u);
        this.timePlots.push(u);
      });
    }
    new ResizeObserver(() => this.resize()).observe(container);
  }

  width(el) {
    return Math.max(240, Math.floor(el.getBoundingClientRect().width || this.container.clientWidth || 600));
  }

  marker(u, color) {
    const d = document.createElement("div");
    d.className = "xy-marker";
    d.style.borderColor = color;
    u.over.appendChild(d);
    return d;
  }

  placeCursor(u) {
    if (this.time === undefined) return;
    const x = u.valToPos(this.time, "x");
    const inside = x >= 0 && x <= u.over.clientWidth;
    u.timeCursor.style.display = inside ? "block" : "none";
    u.timeCursor.style.transform = `translateX(${x}px)`;
  }

  setTime(t) {
    this.time = t;
    if (!this.src) return;
    for (const u of this.timePlots) this.placeCursor(u);
    const i = sampleAt(this.src.times, t);
    const { u, data, dots } = this.com;
    let s = 1;
    for (const dot of dots) {
      if (!dot) continue;
      const xy = data[s++];
      const x = u.valToPos(xy[0][i], "x"), y = u.valToPos(xy[1][i], "y");
      dot.style.display = Number.isFinite(x) && Number.isFinite(y) ? "block" : "none";
      dot.style.transform = `translate(${x}px, ${y}px)`;
    }
  }

  resize() {
    for (const u of this.plots) {
      const w = this.width(u.root.parentElement);
      if (Math.abs(w - u.width) > 1) u.setSize({ width: w, height: u.height });
    }
    if (this.time !== undefined) this.setTime(this.time);
  }
}
