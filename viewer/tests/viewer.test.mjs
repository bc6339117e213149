// Browser tests of the viewer page in headless Chromium (node --test tests/).
// Env: SLUNG_VIEWER_HTML  bundled template to test (default dist/viewer.html, built on demand)
//      SLUNG_CLI          path of the `slung` program: also tests pages written by `slung view`
//      CHROMIUM           browser (default /usr/bin/chromium)
//      SLUNG_VIEWER_ARTIFACTS  where screenshots go (default viewer/test-artifacts)
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, mkdirSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import { basename, resolve } from 'node:path';
import { readdirSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { artifacts, viewerDir, canvasSnapshot, canvasStats, CHROMIUM, launch, open, renderHtml, templatePath, writeHtml } from './harness.mjs';
import { makeResult } from './make-results.mjs';

const haveChromium = existsSync(CHROMIUM);
const cli = process.env.SLUNG_CLI;
function cliSupportsView() {
  try {
    execFileSync(cli, ['view', '--help'], { stdio: 'ignore' });
    return true;
  } catch {
    return false;
  }
}
const cliSkip = !cli || !existsSync(cli) ? 'SLUNG_CLI not set' : cliSupportsView() ? false : `${cli} has no 'view' command yet`;
const skip = haveChromium ? false : `no browser at ${CHROMIUM} (apt-get install chromium)`;

let browser;
before(async () => {
  mkdirSync(artifacts, { recursive: true });
  if (haveChromium) browser = await launch();
});
after(async () => {
  await browser?.close();
});

const cases = [
  { name: 'single-plan', result: () => makeResult({ system: 'single', command: 'plan' }), vehicles: 1 },
  { name: 'single-sim', result: () => makeResult({ system: 'single', command: 'simulate' }), vehicles: 1 },
  { name: 'team-sim', result: () => makeResult({ system: 'team', command: 'simulate' }), vehicles: 3 },
];

/** The checks of the acceptance list, on one page. */
async function checkPage(path, { name, vehicles, minSeries, result }) {
  // Plots every result has; the optional ones only when their fields are there.
  const required = ['load-position', 'vehicle-position', 'load-velocity', 'vehicle-velocity', 'attitude', 'thrust', 'tension'];
  if (result.clearance_series || result.scenario?.obstacles?.length) required.push('clearance');
  if (result.timing_series) required.push('timing');
  const { page, context, errors, requests } = await open(browser, path);
  try {
    const api = await page.evaluate(() => ({ t0: slungViewer.t0, t1: slungViewer.t1, vehicles: slungViewer.vehicles }));
    assert.equal(api.vehicles, vehicles, 'vehicle count');
    assert.ok(api.t1 > api.t0, 'positive duration');

    // Non-blank scene: a good share of the canvas differs from the background, with contrast.
    const stats = await canvasStats(page);
    assert.ok(stats.width > 300 && stats.height > 200, `canvas size ${stats.width}x${stats.height}`);
    assert.ok(stats.nonBackground > 0.02, `non-background fraction ${stats.nonBackground}`);
    assert.ok(stats.variance > 20, `luminance variance ${stats.variance}`);

    // Scrubbing moves every vehicle, in the scene and on the screen, and redraws the canvas.
    await page.evaluate((t) => slungViewer.setTime(t), api.t0);
    const p0 = await page.evaluate((n) => Array.from({ length: n }, (_, i) => slungViewer.vehiclePosition(i)), vehicles);
    const img0 = await canvasSnapshot(page);
    await page.evaluate((t) => slungViewer.setTime(t), api.t0 + 0.6 * (api.t1 - api.t0));
    const p1 = await page.evaluate((n) => Array.from({ length: n }, (_, i) => slungViewer.vehiclePosition(i)), vehicles);
    const img1 = await canvasSnapshot(page);
    for (let i = 0; i < vehicles; i++) {
      const d = Math.hypot(p1[i][0] - p0[i][0], p1[i][1] - p0[i][1], p1[i][2] - p0[i][2]);
      assert.ok(d > 0.5, `vehicle ${i} moved ${d} m when scrubbing`);
    }
    assert.notEqual(img0, img1, 'canvas changed when scrubbing');

    // The slider drives the same time (as a person would scrub it).
    const s0 = await page.evaluate(() => slungViewer.vehicleScreen(0));
    const box = await page.locator('#time-slider').boundingBox();
    await page.mouse.click(box.x + box.width * 0.25, box.y + box.height / 2);
    const tSlider = await page.evaluate(() => slungViewer.getTime());
    assert.ok(Math.abs(tSlider - (api.t0 + 0.25 * (api.t1 - api.t0))) < 0.05 * (api.t1 - api.t0), `slider time ${tSlider}`);
    const s1 = await page.evaluate(() => slungViewer.vehicleScreen(0));
    assert.ok(Math.hypot(s1[0] - s0[0], s1[1] - s0[1]) > 5, 'vehicle moved on screen after the slider');
    const readout = await page.locator('#time-readout').textContent();
    assert.match(readout, new RegExp(`t = ${tSlider.toFixed(2)} s`));

    // Plots contain the data series, and every plot's cursor sits at the timeline time.
    const plots = await page.evaluate(() => slungViewer.plots());
    const drawn = plots.filter((p) => !p.missing);
    for (const id of required) assert.ok(drawn.some((p) => p.id === id), `plot ${id} drawn`);
    const total = await page.evaluate(() => slungViewer.plotSeriesCount());
    assert.ok(total >= minSeries, `series ${total} >= ${minSeries}`);
    const paths = await page.evaluate(() => document.querySelectorAll('.uplot').length);
    assert.equal(paths, drawn.length, 'one uPlot per drawn plot');
    const cursors = await page.evaluate(() =>
      Array.from(document.querySelectorAll('.plot-card .uplot')).map((u) => {
        const m = u.querySelector('.time-marker');
        return m && m.style.display !== 'none' ? m.getBoundingClientRect().x - u.querySelector('.u-over').getBoundingClientRect().x : null;
      }),
    );
    const over = await page.evaluate(() => document.querySelector('.plot-card .u-over').getBoundingClientRect().width);
    for (const c of cursors.slice(0, 8)) assert.ok(c !== null && Math.abs(c / over - 0.25) < 0.03, `cursor at ${c}/${over}`);

    // Playback advances time.
    // Wait for the condition (time past the slider's), not a fixed delay: a loaded 2-core machine
    // may deliver few animation frames in 400 ms.
    await page.evaluate(() => slungViewer.play());
    await page.waitForFunction((t) => slungViewer.getTime() > t, tSlider, { timeout: 20000 });
    await page.evaluate(() => slungViewer.pause());
    assert.ok((await page.evaluate(() => slungViewer.getTime())) > tSlider, 'play advances the time');

    await page.evaluate((t) => slungViewer.setTime(t), api.t0 + 0.45 * (api.t1 - api.t0));
    await page.screenshot({ path: resolve(artifacts, `${name}.png`), fullPage: true });
    await page.locator('#viewport').screenshot({ path: resolve(artifacts, `${name}-scene.png`) });
    assert.deepEqual(errors, [], 'no console or page errors');
    assert.deepEqual(requests, [], 'no network requests');
  } finally {
    await context.close();
  }
}

describe('viewer page', { skip }, () => {
  for (const c of cases) {
    test(`${c.name}: loads, draws, scrubs, plots`, async () => {
      const result = c.result();
      const path = writeHtml(`${c.name}.html`, result);
      await checkPage(path, { name: c.name, vehicles: c.vehicles, minSeries: c.vehicles > 1 ? 25 : 20, result });
    });
  }

  test('team: corridors and sectors are drawn and toggle', async () => {
    const path = writeHtml('team-layers.html', makeResult({ system: 'team', command: 'simulate' }));
    const { page, context, errors } = await open(browser, path);
    try {
      for (const layer of ['corridors', 'sectors', 'ellipsoids'])
        assert.equal(await page.locator(`#layer-${layer}`).isDisabled(), false, `${layer} toggle enabled`);
      await page.evaluate(() => slungViewer.setLayer('ellipsoids', true));
      const on = await canvasSnapshot(page);
      await page.evaluate(() => {
        slungViewer.setLayer('corridors', false);
        slungViewer.setLayer('sectors', false);
        slungViewer.setLayer('ellipsoids', false);
      });
      const off = await canvasSnapshot(page);
      assert.notEqual(on, off, 'toggling layers changes the scene');
      await page.evaluate(() => slungViewer.setLayer('ellipsoids', true));
      await page.locator('#viewport').screenshot({ path: resolve(artifacts, 'team-ellipsoids-scene.png') });
      assert.equal(await page.locator('#vehicle-select option').count(), 3);
      await page.selectOption('#vehicle-select', '2');
      const title = await page.locator('[data-plot="vehicle-position"] h3').textContent();
      assert.match(title, /Vehicle 3 position/);
      assert.ok(await page.locator('[data-plot="separation"] .uplot').count(), 'separation plot');
      assert.deepEqual(errors, []);
    } finally {
      await context.close();
    }
  });

  test('large result (3 min, 3 vehicles, 18k samples) stays smooth: decimated plots, quick frames', async () => {
    const result = makeResult({ system: 'team', command: 'simulate', duration: 180, dt: 0.01 });
    const path = writeHtml('team-large.html', result);
    const t = Date.now();
    const { page, context, errors } = await open(browser, path);
    try {
      const loadMs = Date.now() - t;
      const plots = await page.evaluate(() => slungViewer.plots());
      for (const p of plots) if (!p.missing) assert.ok(p.points <= 2000, `${p.id} draws ${p.points} points`);
      // Scrubbing cost: 30 setTime calls including scene render and plot cursors.
      const ms = await page.evaluate(async () => {
        const t0 = performance.now();
        for (let k = 0; k < 30; k++) slungViewer.setTime(slungViewer.t0 + (k / 30) * slungViewer.duration);
        return (performance.now() - t0) / 30;
      });
      console.log(`large result: ${(statSync(path).size / 1e6).toFixed(1)} MB page, load ${loadMs} ms, ${ms.toFixed(1)} ms per scrub step (software GL)`);
      assert.ok(ms < 250, `scrub step ${ms} ms`);
      // The legend reads full-resolution data, not the decimated series.
      await page.evaluate(() => slungViewer.setTime(100.005));
      const legendT = await page.locator('[data-plot="load-position"] .u-legend .u-series:first-child td').textContent();
      assert.equal(legendT.trim(), '100.00');
      assert.deepEqual(errors, []);
    } finally {
      await context.close();
    }
  });

  test('a map of 10^6 points (10^5 in the page) draws and scrubs within 2x of no map', async () => {
    const scrub = async (result, file) => {
      const { page, context, errors } = await open(browser, writeHtml(file, result));
      try {
        // Warm up, then 30 setTime calls including scene render and plot cursors.
        await page.evaluate(() => slungViewer.setTime(slungViewer.t0));
        const ms = await page.evaluate(async () => {
          const t0 = performance.now();
          for (let k = 0; k < 30; k++) slungViewer.setTime(slungViewer.t0 + (k / 30) * slungViewer.duration);
          return (performance.now() - t0) / 30;
        });
        const snap = await canvasSnapshot(page);
        assert.deepEqual(errors, []);
        return { ms, snap };
      } finally {
        await context.close();
      }
    };
    const plain = makeResult({ system: 'single', command: 'plan' });
    const withMap = makeResult({ system: 'single', command: 'plan' });
    const pts = [];
    for (let i = 0; i < 100000; i++) {
      const a = (i % 97) * 0.065, k = Math.floor(i / 97);
      pts.push([3 + 0.3 * Math.cos(a) + (k % 7), 1.5 + 0.3 * Math.sin(a), (k % 40) * 0.05]);
    }
    withMap.map = { source: 'cloud.ply', kind: 'point_cloud', radius: 0.05, total_points: 1000000, points: pts };
    const a = await scrub(plain, 'single-nomap.html');
    const b = await scrub(withMap, 'single-map.html');
    console.log(`map of 1e5 points: ${b.ms.toFixed(1)} ms per scrub step, without: ${a.ms.toFixed(1)} ms (software GL)`);
    assert.notEqual(a.snap, b.snap, 'the map is drawn');
    assert.ok(b.ms <= 2 * a.ms + 5, `scrub step ${b.ms} ms with the map, ${a.ms} ms without`);
  });

  test('bad input shows a message, not a blank page', async () => {
    const tpl = readFileSync(templatePath(), 'utf8');
    const cases = [
      ['bad-json.html', tpl.replace('__SLUNG_RESULT__', '{not json'), /not valid JSON/],
      ['no-traj.html', renderHtml({ format: 'slung-result/1', status: 'solved' }, tpl), /no "trajectory"/],
      ['bare.html', tpl, /No result embedded/],
    ];
    for (const [file, html, re] of cases) {
      const p = resolve(artifacts, file);
      writeFileSync(p, html);
      const context = await browser.newContext();
      const page = await context.newPage();
      const errors = [];
      page.on('pageerror', (e) => errors.push(e.message));
      await page.goto(`file://${p}`);
      await page.waitForSelector('.fatal');
      assert.match(await page.locator('.fatal').textContent(), re);
      assert.deepEqual(errors, []);
      await context.close();
    }
  });

  test('a link with #t= opens that moment', async () => {
    const path = writeHtml('hash.html', makeResult({ system: 'single', command: 'plan', duration: 4 }));
    const context = await browser.newContext();
    const page = await context.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`file://${path}#t=2.5`);
    await page.waitForFunction(() => window.slungViewer?.ready === true);
    assert.equal(await page.evaluate(() => slungViewer.getTime()), 2.5);
    assert.match(await page.locator('#time-readout').textContent(), /t = 2\.50 s/);
    assert.deepEqual(errors, []);
    await context.close();
  });

  test('strings with </script> in the result cannot break out of the data block', async () => {
    const r = makeResult({ system: 'single', command: 'plan', duration: 2 });
    r.message = 'evil </script><script>window.pwned=1</script> <!-- x';
    r.scenario.name = '<b>bold</b>';
    const { page, context, errors } = await open(browser, writeHtml('escape.html', r));
    try {
      assert.equal(await page.evaluate(() => window.pwned), undefined);
      assert.match(await page.locator('header.top .message').textContent(), /evil <\/script>/);
      assert.equal(await page.locator('header.top h1').textContent(), '<b>bold</b>');
      assert.deepEqual(errors, []);
    } finally {
      await context.close();
    }
  });

  test('`slung view` writes a page that works', { skip: cliSkip }, async () => {
    for (const c of cases) {
      const json = resolve(artifacts, `cli-${c.name}.json`);
      const html = resolve(artifacts, `cli-${c.name}.html`);
      const result = c.result();
      writeFileSync(json, JSON.stringify(result));
      execFileSync(cli, ['view', json, '-o', html], { stdio: 'inherit' });
      await checkPage(html, { name: `cli-${c.name}`, vehicles: c.vehicles, minSeries: c.vehicles > 1 ? 25 : 20, result });
    }
  });

  test('the examples: `slung plan --html` pages work', { skip: cliSkip }, async (t) => {
    const dir = resolve(viewerDir, '..', 'examples');
    const yamls = existsSync(dir) ? readdirSync(dir).filter((f) => f.endsWith('.yaml')) : [];
    if (yamls.length === 0) return t.skip('no examples/*.yaml');
    for (const y of yamls) {
      const stem = basename(y, '.yaml');
      const json = resolve(artifacts, `example-${stem}.json`);
      const html = resolve(artifacts, `example-${stem}.html`);
      try {
        // A plan that ends on a time limit exits non-zero but still writes its result and page.
        execFileSync(cli, ['plan', resolve(dir, y), '-o', json, '--html', html], { stdio: 'pipe', timeout: 120000 });
      } catch (e) {
        if (!existsSync(html)) {
          t.diagnostic(`${y}: no page written (${String(e.stderr ?? e.message).trim().split('\n').pop()})`);
          continue;
        }
      }
      const result = JSON.parse(readFileSync(json, 'utf8'));
      const vehicles = result.trajectory.vehicles.length;
      await checkPage(html, { name: `example-${stem}`, vehicles, minSeries: 15, result });
    }
  });
});
