// npm run build: a self-contained dist/ that drill_bridge serves as static files.
//   dist/index.html, dist/style.css, dist/js/*.js (the page's ES modules, copied as written),
//   dist/vendor/uPlot.esm.js and uPlot.min.css (from node_modules, the version package-lock pins).
// No bundler: the modules are plain ES modules and the browser loads them as they are.
import { cpSync, existsSync, mkdirSync, readdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const dist = join(root, "dist");
const uplot = join(root, "node_modules", "uplot", "dist");
for (const f of ["uPlot.esm.js", "uPlot.min.css"]) {
  if (!existsSync(join(uplot, f))) {
    console.error(`build: ${join(uplot, f)} is missing: run npm ci in drill_panel first`);
    process.exit(1);
  }
}
rmSync(dist, { recursive: true, force: true });
mkdirSync(join(dist, "js"), { recursive: true });
mkdirSync(join(dist, "vendor"), { recursive: true });
const version = JSON.parse(readFileSync(join(root, "node_modules", "uplot", "package.json"), "utf8")).version;
for (const f of ["uPlot.esm.js", "uPlot.min.css"]) cpSync(join(uplot, f), join(dist, "vendor", f));
for (const f of readdirSync(join(root, "src"))) {
  if (f.endsWith(".js")) cpSync(join(root, "src", f), join(dist, "js", f));
}
cpSync(join(root, "src", "style.css"), join(dist, "style.css"));
const html = readFileSync(join(root, "index.html"), "utf8").replaceAll("{{UPLOT_VERSION}}", version);
writeFileSync(join(dist, "index.html"), html);
console.log(`build: wrote ${dist} (uPlot ${version})`);
