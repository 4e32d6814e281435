// What `foothold view FILE.mcap -o FILE.html` does to the template, for trying the page without
// the C++ side: node test/embed.mjs TEMPLATE.html FILE.mcap OUT.html
import fs from "node:fs";

const [template, mcap, out] = process.argv.slice(2);
if (!out) {
  console.error("usage: node test/embed.mjs TEMPLATE.html FILE.mcap OUT.html");
  process.exit(2);
}
const placeholder = ["@@FOOTHOLD", "RECORDING", "BASE64@@"].join("_");
const html = fs.readFileSync(template, "utf8");
const at = html.indexOf(placeholder);
if (at < 0 || html.indexOf(placeholder, at + 1) >= 0) {
  console.error(`${template}: the placeholder is not there exactly once`);
  process.exit(1);
}
const base64 = fs.readFileSync(mcap).toString("base64");
fs.writeFileSync(out, html.slice(0, at) + base64 + html.slice(at + placeholder.length));
console.log(`wrote ${out}: ${html.length - placeholder.length + base64.length} bytes`);
