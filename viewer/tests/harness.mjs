// Shared helpers for the browser tests: render a result into the template, drive headless Chromium.
import { existsSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { execFileSync } from 'node:child_process';

export const here = dirname(fileURLToPath(import.meta.url));
export const viewerDir = resolve(here, '..');
export const artifacts = resolve(process.env.SLUNG_VIEWER_ARTIFACTS ?? resolve(viewerDir, 'test-artifacts'));
export const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const PLACEHOLDER = '__SLUNG_RESULT__';

/** The bundled template: $SLUNG_VIEWER_HTML, else dist/viewer.html (built on demand). */
export function templatePath() {
  if (process.env.SLUNG_VIEWER_HTML) return resolve(process.env.SLUNG_VIEWER_HTML);
  const p = resolve(viewerDir, 'dist/viewer.html');
  if (!existsSync(p)) execFileSync(process.execPath, [resolve(viewerDir, 'build.mjs')], { stdio: 'inherit' });
  return p;
}

/** The same substitution as slung::io::render_view_html: every '<' in the JSON becomes \u003c. */
export function renderHtml(result, template = readFileSync(templatePath(), 'utf8')) {
  const json = JSON.stringify(result).replace(/</g, '\\u003c');
  const at = template.indexOf(PLACEHOLDER);
  if (at < 0) throw new Error('template has no data placeholder');
  return template.slice(0, at) + json + template.slice(at + PLACEHOLDER.length);
}

export function writeHtml(name, result) {
  const p = resolve(artifacts, name);
  writeFileSync(p, renderHtml(result));
  return p;
}

export async function launch() {
  const { chromium } = await import('playwright-core');
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: [
      '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    ],
  });
}

/** Opens a page from disk; collects console errors, page errors and any network request. */
export async function open(browser, htmlPath, viewport = { width: 1400, height: 1000 }) {
  const context = await browser.newContext({ viewport, deviceScaleFactor: 1 });
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  page.on('request', (r) => {
    if (!r.url().startsWith('file:') && !r.url().startsWith('data:') && !r.url().startsWith('blob:')) requests.push(r.url());
  });
  await page.goto(pathToFileURL(htmlPath).href, { waitUntil: 'load' });
  await page.waitForFunction(() => window.slungViewer?.ready === true, null, { timeout: 20000 });
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  return { page, context, errors, requests };
}

/** Pixel statistics of the WebGL canvas (drawn with preserveDrawingBuffer). */
export async function canvasStats(page) {
  return page.evaluate(() => {
    const src = document.querySelector('#viewport canvas');
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    const { data } = ctx.getImageData(0, 0, c.width, c.height);
    const bg = [data[0], data[1], data[2]];
    let differ = 0;
    let sum = 0;
    let sum2 = 0;
    const n = data.length / 4;
    for (let i = 0; i < data.length; i += 4) {
      const l = 0.299 * data[i] + 0.587 * data[i + 1] + 0.114 * data[i + 2];
      sum += l;
      sum2 += l * l;
      if (Math.abs(data[i] - bg[0]) + Math.abs(data[i + 1] - bg[1]) + Math.abs(data[i + 2] - bg[2]) > 30) differ++;
    }
    const mean = sum / n;
    return { width: c.width, height: c.height, nonBackground: differ / n, variance: sum2 / n - mean * mean };
  });
}

/** Hash-free comparison: fraction of pixels that differ between two canvas captures. */
export async function canvasSnapshot(page) {
  return page.evaluate(() => document.querySelector('#viewport canvas').toDataURL('image/png'));
}
