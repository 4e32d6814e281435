// Bundles the replay page into ONE self-contained file: node build.mjs OUT_DIR
// writes OUT_DIR/viewer_template.html (all JS and CSS inline, no external reference). The
// template holds the placeholder @@FOOTHOLD_RECORDING_BASE64@@ exactly once, inside
//   <script id="foothold-recording" type="application/octet-stream">...</script>
// which `foothold view` replaces with the base64 text of an MCAP file.
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import * as esbuild from "esbuild";

const here = path.dirname(fileURLToPath(import.meta.url));
const outDir = process.argv[2];
if (!outDir) {
  console.error("usage: node build.mjs OUT_DIR");
  process.exit(2);
}
// Written in pieces so that this file, like the bundle, never holds it whole.
const PLACEHOLDER = ["@@FOOTHOLD", "RECORDING", "BASE64@@"].join("_");
const DATA_ELEMENT = `<script id="foothold-recording" type="application/octet-stream">${PLACEHOLDER}</script>`;

const result = await esbuild.build({
  entryPoints: [path.join(here, "src", "main.js")],
  bundle: true,
  minify: true,
  format: "iife",
  platform: "browser",
  target: ["chrome109", "firefox115", "safari16"],
  outdir: "out", // not written: write is false
  write: false,
  legalComments: "eof",
  charset: "utf8",
  logLevel: "warning",
  define: { "process.env.NODE_ENV": '"production"' },
});
const js = new TextDecoder().decode(result.outputFiles.find((f) => f.path.endsWith(".js")).contents);
const css = new TextDecoder().decode(result.outputFiles.find((f) => f.path.endsWith(".css"))?.contents ?? new Uint8Array());

const problems = [];
// Inline script/style safety: no closing tag and no HTML comment opener inside them. esbuild
// already escapes "</script" in strings; anything left is escaped here ("<\/" is the same
// string in JS and in a regular expression).
const safeJs = js.replace(/<\/(script)/gi, "<\\/$1");
const safeCss = css.replace(/<\/(style)/gi, "<\\/$1");
if (/<\/script/i.test(safeJs)) problems.push("the bundled JS contains </script");
if (/<!--|<script/i.test(safeJs)) problems.push("the bundled JS contains <!-- or <script (unsafe inside an inline script)");
if (/<\/style/i.test(safeCss)) problems.push("the bundled CSS contains </style");
if (safeJs.includes(PLACEHOLDER) || safeCss.includes(PLACEHOLDER)) problems.push("the bundle contains the recording placeholder");

const template = fs.readFileSync(path.join(here, "src", "index.html"), "utf8");
if (!template.includes(DATA_ELEMENT)) problems.push("src/index.html lacks the recording element");
// Function replacers: the bundle is full of "$" that a replacement string would interpret.
const html = template
  .replace("<!--FOOTHOLD_STYLE-->", () => `<style>\n${safeCss}</style>`)
  .replace("<!--FOOTHOLD_SCRIPT-->", () => `<script>\n${safeJs}</script>`);

const count = html.split(PLACEHOLDER).length - 1;
if (count !== 1) problems.push(`the page contains the placeholder ${count} times, expected once`);
if (!html.includes(DATA_ELEMENT)) problems.push("the page lacks the recording element");
// No external reference: no src/href attribute in the markup, no CSS url() (other than data:)
// or @import in the style.
if (/<(script|link|img|iframe|source|audio|video|embed|object)\b[^>]*\s(src|href|data)\s*=/i.test(template))
  problems.push("src/index.html has an element with src/href");
if (/url\(\s*['"]?(?!data:)[^'")\s]/i.test(safeCss)) problems.push("the CSS has a url() that is not data:");
if (/@import/i.test(safeCss)) problems.push("the CSS has an @import");
if (problems.length) {
  for (const p of problems) console.error(`build.mjs: ${p}`);
  process.exit(1);
}
fs.mkdirSync(outDir, { recursive: true });
const out = path.join(outDir, "viewer_template.html");
fs.writeFileSync(out, html);
const urls = (html.match(/https?:\/\/[^\s"'`)<>]*/g) ?? []).length;
console.log(`wrote ${out}: ${html.length} bytes (JS ${safeJs.length}, CSS ${safeCss.length}); ${urls} URL-like strings in library code and comments, none loaded`);
