// Bundles the viewer into ONE self-contained HTML file (all JS and CSS inlined) with a placeholder
// for the result JSON: <script id="slung-data" type="application/json">__SLUNG_RESULT__</script>.
// Usage: node build.mjs [--out PATH]   (default dist/viewer.html)
import { build } from 'esbuild';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const outIdx = args.indexOf('--out');
const out = resolve(outIdx >= 0 ? args[outIdx + 1] : resolve(here, 'dist/viewer.html'));
const PLACEHOLDER = '__SLUNG_RESULT__';

const result = await build({
  entryPoints: [resolve(here, 'src/main.ts')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: 'es2020',
  write: false,
  legalComments: 'none',
  logLevel: 'warning',
});
// Inside an inline <script>, "</script" would end the element; esbuild escapes it in strings,
// but check so that a future dependency cannot silently break the page.
let js = result.outputFiles[0].text;
if (/<\/script/i.test(js)) js = js.replace(/<\/script/gi, '<\\/script');
if (js.includes(PLACEHOLDER)) throw new Error('bundle must not contain the data placeholder');

const css = [
  readFileSync(resolve(here, 'node_modules/uplot/dist/uPlot.min.css'), 'utf8'),
  readFileSync(resolve(here, 'src/style.css'), 'utf8'),
].join('\n');
const template = readFileSync(resolve(here, 'src/index.html'), 'utf8');
const html = template
  .replace('/*__SLUNG_CSS__*/', () => css)
  .replace('/*__SLUNG_JS__*/', () => js);
if (html.split(PLACEHOLDER).length !== 2) throw new Error('template must hold the data placeholder exactly once');

mkdirSync(dirname(out), { recursive: true });
writeFileSync(out, html);
console.log(`viewer: wrote ${out} (${(html.length / 1024).toFixed(0)} KiB)`);
