// Opens a replay page (foothold view's output) in headless Debian chromium and checks it:
//
//   node test/browser_test.mjs --html PAGE.html --out-dir DIR [--chromium /usr/bin/chromium]
//        [--timeout 120] [--min-pixels 300] [--times 0.1,0.6] [--no-follow]
//
//  * the page loads from file:// and window.foothold.ready resolves (the recording decoded and
//    the first frame drawn), with no console error, no page error, and no request other than
//    file: and data: URLs;
//  * it seeks to two times (fractions of the duration, default 10 % and 60 %), the camera
//    following the robot (--no-follow: fixed), and saves DIR/view_t1.png and DIR/view_t2.png;
//  * from the screenshots' pixels: in the 3D view (the overlays masked out), pixels of the
//    robot's flat colour (window.foothold.robotColor) number more than --min-pixels in both, and
//    they differ between the two (centroid moved by 2 px or more, or more than 5 % of the pixels
//    not in common): the robot is posed from robot_state. DIR/view_page.png: the whole page.
// Exit code 0 pass, 1 fail, 77 (skip) when chromium is not installed.
import fs from "node:fs";
import path from "node:path";
import { pathToFileURL } from "node:url";
import puppeteer from "puppeteer-core";
import { PNG } from "pngjs";
import { parseArgs } from "./idl.mjs";

const args = parseArgs(process.argv.slice(2), ["no-follow"]);
if (!args.html || !args["out-dir"]) {
  console.error("usage: node test/browser_test.mjs --html PAGE.html --out-dir DIR [--chromium PATH] [--timeout S] [--min-pixels N] [--times F1,F2] [--no-follow]");
  process.exit(2);
}
const chromium = args.chromium ?? process.env.CHROMIUM ?? "/usr/bin/chromium";
if (!fs.existsSync(chromium)) {
  console.log(`SKIP: chromium not found (${chromium})`);
  process.exit(77);
}
const timeout = Number(args.timeout ?? 120) * 1000;
const minPixels = Number(args["min-pixels"] ?? 300);
const fractions = (args.times ?? "0.1,0.6").split(",").map(Number);
const outDir = args["out-dir"];
fs.mkdirSync(outDir, { recursive: true });
const url = pathToFileURL(path.resolve(args.html)).href;

let failures = 0, passes = 0;
const check = (cond, what) => {
  if (cond) passes++;
  else failures++;
  console.log(`${cond ? "ok  " : "FAIL"} ${what}`);
};

const consoleErrors = [], pageErrors = [], foreignRequests = [], warnings = [];
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"],
  defaultViewport: { width: 1280, height: 900, deviceScaleFactor: 1 },
  protocolTimeout: timeout + 60000,
});
let exitCode = 1;
try {
  const page = await browser.newPage();
  page.on("console", (m) => {
    if (m.type() === "error") consoleErrors.push(m.text());
    else if (m.type() === "warn" || m.type() === "warning") warnings.push(m.text());
  });
  page.on("pageerror", (e) => pageErrors.push(e.message ?? String(e)));
  page.on("request", (r) => {
    const u = r.url();
    if (!u.startsWith("file:") && !u.startsWith("data:")) foreignRequests.push(u);
  });
  const t0 = Date.now();
  await page.goto(url, { waitUntil: "load", timeout });
  const ready = await page.evaluate(
    (ms) =>
      Promise.race([
        window.foothold.ready.then(() => ({ ok: true })),
        new Promise((r) => setTimeout(() => r({ ok: false, error: `not ready after ${ms / 1000} s` }), ms)),
      ]).catch((e) => ({ ok: false, error: String(e?.message ?? e) })),
    timeout,
  );
  check(ready.ok, `window.foothold.ready resolved in ${((Date.now() - t0) / 1000).toFixed(1)} s${ready.ok ? "" : `: ${ready.error}`}`);
  if (ready.ok) {
    const meta = await page.evaluate(() => ({
      duration: window.foothold.duration,
      start: window.foothold.startTime,
      color: window.foothold.robotColor,
      warnings: window.foothold.warnings,
    }));
    console.log(`     duration ${meta.duration} s from ${meta.start} s, robot colour rgb(${meta.color.join(", ")})`);
    check(Number.isFinite(meta.duration) && meta.duration > 0, `duration ${meta.duration} s > 0`);
    // The camera follows the robot (the page's default) so that it stays in view however far it
    // walks; --no-follow keeps the first view (the base's motion then moves the pixels too).
    if (args["no-follow"]) await page.evaluate(() => window.foothold.setFollow?.(false));

    const shots = [];
    for (const [k, fraction] of fractions.entries()) {
      const t = (Number.isFinite(meta.start) ? meta.start : 0) + fraction * meta.duration;
      const reached = await page.evaluate((t) => window.foothold.seek(t).then(() => window.foothold.time()), t);
      const file = path.join(outDir, `view_t${k + 1}.png`);
      const rects = await page.evaluate(() => {
        const r = (id) => {
          const el = document.getElementById(id);
          if (!el || el.offsetParent === null) return null;
          const b = el.getBoundingClientRect();
          return { x: b.left, y: b.top, w: b.width, h: b.height };
        };
        const canvas = document.querySelector("#view3d-canvas canvas");
        const b = canvas?.getBoundingClientRect();
        return { canvas: b && { x: b.left, y: b.top, w: b.width, h: b.height }, masks: [r("info"), r("key3d")].filter(Boolean) };
      });
      await page.screenshot({ path: file });
      const png = PNG.sync.read(fs.readFileSync(file));
      shots.push({ t: reached, file, stats: robotPixels(png, rects, meta.color) });
      const s = shots[k].stats;
      console.log(`     t = ${reached.toFixed(3)} s: ${file}: ${s.count} robot pixels in the 3D view, centroid (${s.cx.toFixed(1)}, ${s.cy.toFixed(1)}), box x ${s.x0}..${s.x1} y ${s.y0}..${s.y1}`);
      check(Math.abs(reached - t) < 1e-6, `seek(${t.toFixed(3)}) reached t = ${reached.toFixed(3)} s`);
      check(s.count > minPixels, `robot drawn at t = ${reached.toFixed(3)} s (${s.count} > ${minPixels} pixels of its colour)`);
    }
    if (shots.length >= 2) {
      const [a, b] = shots;
      const shift = Math.hypot(a.stats.cx - b.stats.cx, a.stats.cy - b.stats.cy);
      let common = 0;
      for (const p of a.stats.set) if (b.stats.set.has(p)) common++;
      const union = a.stats.set.size + b.stats.set.size - common;
      const differ = union ? 1 - common / union : 0;
      console.log(`     centroid shift ${shift.toFixed(1)} px; ${(100 * differ).toFixed(1)} % of the robot pixels not in common`);
      check(shift >= 2 || differ > 0.05, `the robot moved between t = ${a.t.toFixed(3)} s and t = ${b.t.toFixed(3)} s`);
    }
    await page.screenshot({ path: path.join(outDir, "view_page.png"), fullPage: true });
    console.log(`     whole page: ${path.join(outDir, "view_page.png")}`);
    const state = await page.evaluate(() => ({ error: window.foothold.error, warnings: window.foothold.warnings }));
    check(!state.error, `no error shown in the page${state.error ? `: ${state.error}` : ""}`);
    for (const w of state.warnings) console.log(`     page notice: ${w}`);
  }
  check(consoleErrors.length === 0, `no console error${consoleErrors.length ? `: ${consoleErrors.slice(0, 5).join(" | ")}` : ""}`);
  check(pageErrors.length === 0, `no page error (uncaught exception)${pageErrors.length ? `: ${pageErrors.slice(0, 5).join(" | ")}` : ""}`);
  check(foreignRequests.length === 0, `no request other than file: and data:${foreignRequests.length ? `: ${foreignRequests.slice(0, 5).join(", ")}` : ""}`);
  exitCode = failures ? 1 : 0;
} catch (e) {
  console.log(`FAIL ${e.stack ?? e}`);
  failures++;
} finally {
  await browser.close();
}
console.log(`${passes} passed, ${failures} failed`);
process.exit(failures ? 1 : exitCode);

/** Pixels of the robot colour within the canvas rectangle, outside the overlay rectangles. */
function robotPixels(png, rects, color, tolerance = 12) {
  const { width, data } = png;
  const c = rects.canvas ?? { x: 0, y: 0, w: png.width, h: png.height };
  const inMask = (x, y) => rects.masks.some((m) => x >= m.x - 1 && x < m.x + m.w + 1 && y >= m.y - 1 && y < m.y + m.h + 1);
  const set = new Set();
  let sx = 0, sy = 0, x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  const xa = Math.max(0, Math.floor(c.x)), xb = Math.min(png.width, Math.ceil(c.x + c.w));
  const ya = Math.max(0, Math.floor(c.y)), yb = Math.min(png.height, Math.ceil(c.y + c.h));
  for (let y = ya; y < yb; y++)
    for (let x = xa; x < xb; x++) {
      const i = (y * width + x) * 4;
      if (Math.abs(data[i] - color[0]) > tolerance || Math.abs(data[i + 1] - color[1]) > tolerance || Math.abs(data[i + 2] - color[2]) > tolerance) continue;
      if (inMask(x, y)) continue;
      set.add(y * width + x);
      sx += x;
      sy += y;
      x0 = Math.min(x0, x), x1 = Math.max(x1, x), y0 = Math.min(y0, y), y1 = Math.max(y1, y);
    }
  const count = set.size;
  return { count, set, cx: count ? sx / count : NaN, cy: count ? sy / count : NaN, x0, x1, y0, y1 };
}
