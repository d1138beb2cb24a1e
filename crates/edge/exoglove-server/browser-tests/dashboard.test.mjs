// Browser tests of the exoglove dashboard in real headless Chromium.
// Run with scripts/browser-tests (it installs Chromium and builds the server).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { EXTERNAL_CMD, ensureCli, exogloveModel, launchBrowser, linkageGolden, newPage, screenshot, screenshotPath, startServer } from './harness.mjs';

let browser;
before(async () => { browser = await launchBrowser(); });
after(async () => { if (browser) await browser.close(); });

/**
 * Runs `body(page, server)` with a fresh server (`cmd`: a shell command
 * starting another one on $PORT) and page; always screenshots and cleans up.
 */
async function withDashboard(name, body, cmd) {
  const server = await startServer(undefined, cmd);
  const { context, page, errors } = await newPage(browser);
  try {
    await page.goto(server.url, { waitUntil: 'load' });
    let stopping = false;
    const died = server.exited.then(({ code, signal }) => {
      if (!stopping) throw new Error(`the server exited during the test (code ${code}, signal ${signal})`);
    });
    try {
      await Promise.race([body(page, server), died]);
    } finally {
      stopping = true;
    }
    assert.deepEqual(errors, [], 'no errors in the page');
  } catch (e) {
    // The reporter prints the stack (which holds the message as it was thrown).
    const log = '\n--- server output (last 3000 characters) ---\n' + server.log().slice(-3000);
    if (typeof e.stack === 'string') e.stack += log;
    else e.message += log;
    throw e;
  } finally {
    await screenshot(page, name).catch(() => {});
    await context.close();
    await server.stop();
  }
}

// A pipeline that calibrates itself before streaming needs longer than the synthetic server.
// (180 s: a debug build calibrating eight joints on a loaded two-core machine.)
const STREAM_TIMEOUT_MS = EXTERNAL_CMD ? 180000 : 20000;
const connected = (page) => page.waitForFunction(() => {
  const s = document.querySelector('#pill-server').textContent;
  return s === 'server: connected' && window.exoglove.state.samples > 5;
}, null, { timeout: STREAM_TIMEOUT_MS });

const thetaText = (page, joint) => page.locator(`#angles tr[data-joint="${joint}"] .theta`).textContent();

test('the page loads and draws every finger with its four-bar linkage', async () => {
  await withDashboard('01-hand', async (page) => {
    assert.equal(await page.title(), 'exoglove dashboard');
    await connected(page);
    // One SVG per finger, with bones and the links AB, BC of every joint.
    const fingers = await page.locator('#hand .finger').evaluateAll((els) => els.map((e) => e.dataset.finger));
    assert.deepEqual(fingers, ['thumb', 'index', 'middle']);
    const joints = await page.evaluate(() => window.exoglove.state.hello.joints.length);
    assert.equal(joints, 8);
    assert.equal(await page.locator('#hand line.link').count(), 2 * joints);
    assert.equal(await page.locator('#hand line.bone').count(), joints);
    // The drawn links have the calibrated length l1: |AB| = |BC| = l1 (mm = SVG units).
    const lengths = await page.evaluate(() => {
      const out = [];
      for (const j of window.exoglove.state.hello.joints) {
        for (const e of document.querySelectorAll(`#hand line.link[data-joint="${j.name}"]`)) {
          const len = Math.hypot(e.x2.baseVal.value - e.x1.baseVal.value, e.y2.baseVal.value - e.y1.baseVal.value);
          out.push([j.name, j.l1_mm, len]);
        }
      }
      return out;
    });
    assert.equal(lengths.length, joints);
    for (const [name, l1, len] of lengths) assert.ok(Math.abs(len - l1) < 0.05, `${name}: |AB| = ${len} mm, l1 = ${l1} mm`);
    // The page's linkage construction is exoglove_core's (Geometry::linkage_points).
    if (!EXTERNAL_CMD) {
      const golden = linkageGolden();
      assert.ok(golden.length >= 40);
      const worst = await page.evaluate((cases) => {
        let worst = 0;
        for (const c of cases) {
          const p = window.exoglove.linkagePoints(c.h_mm, c.l1_mm, c.theta_rad);
          for (const [k, want] of [['A', c.a_mm], ['B', c.b_mm], ['C', c.c_mm]]) {
            worst = Math.max(worst, Math.abs(p[k][0] - want[0]), Math.abs(p[k][1] - want[1]));
          }
        }
        return worst;
      }, golden);
      assert.ok(worst < 1e-9, `JS and Rust linkage points differ by ${worst} mm`);
    }
    // Status panel filled in with units.
    await page.waitForFunction(() => /Hz$/.test(document.querySelector('#st-rate').textContent));
    assert.match(await page.locator('#st-latency').textContent(), /µs|ms/);
    assert.equal(await page.locator('#st-connected').textContent(), 'connected');
  });
});

test('displayed joint angles change as the hand moves, and the plot draws them', async () => {
  await withDashboard('02-angles-and-plot', async (page) => {
    await connected(page);
    await page.waitForFunction(() => /°$/.test(document.querySelector('#angles tr[data-joint="index.pip"] .theta').textContent));
    // The figure follows the stream: three different values, each with its
    // unit (a generous deadline: a loaded machine runs the page slowly).
    const seen = new Set();
    for (let i = 0; i < 6 || (seen.size < 3 && i < 240); i++) {
      const text = await thetaText(page, 'index.pip');
      assert.match(text, /^-?\d+\.\d °$/, 'theta in degrees with its unit');
      seen.add(text);
      await page.waitForTimeout(250);
    }
    assert.ok(seen.size >= 3, `index.pip showed only ${[...seen]}`);
    // The hand's drawing moves too: the PIP link's end points change.
    const x0 = await page.locator('#hand line.link[data-joint="index.pip"]').first().getAttribute('x2');
    await page.waitForFunction((x) => document.querySelector('#hand line.link[data-joint="index.pip"]').getAttribute('x2') !== x, x0, { timeout: 60000 });
    // The rolling plot has the selected joints' colours in it, once it holds
    // 4 s of the joint (a grasp that stops on an object draws flat stretches,
    // fewer pixels per second than an open-close motion).
    await page.waitForFunction(() => {
      const h = window.exoglove.state.history['index.pip'] || [];
      return h.length > 1 && h[h.length - 1][0] - h[0][0] > 4000;
    }, null, { timeout: 60000 });
    const coloured = await page.evaluate(() => {
      // Pixels of index.pip's colour in the plot.
      const hex = window.exoglove.state.colors['index.pip'];
      const want = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
      const cv = document.querySelector('#plot');
      const d = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (d[i + 3] > 200 && Math.abs(d[i] - want[0]) < 30 && Math.abs(d[i + 1] - want[1]) < 30 && Math.abs(d[i + 2] - want[2]) < 30) n++;
      }
      return n;
    });
    assert.ok(coloured > 500, `only ${coloured} plotted pixels`);
    // Unticking a joint removes it from the plot's legend state.
    await page.locator('#angles tr[data-joint="index.mp"] input').uncheck();
    assert.equal(await page.evaluate(() => window.exoglove.state.selected.has('index.mp')), false);
  });
});

// Whether the server's samples carry force feedback (the synthetic one does).
const FORCE_EXPECTED = !EXTERNAL_CMD || /--force-feedback/.test(EXTERNAL_CMD);

/**
 * Waits for the wizard's result table, or for force-feedback brakes holding
 * the finger for 3 s on end (a finger still closed from the grasp when the
 * placement starts is held only briefly): 'results' | 'held'.
 */
const wizardOutcome = (page, posture = null) => page.waitForFunction((posture) => {
  if (document.querySelector('#wiz-results')) return 'results';
  const w = window.exoglove.wiz;
  const shown = document.querySelector('#wiz-held');
  const held = shown && !shown.hidden && w.held && performance.now() - w.held.since > 3000;
  return held && (posture === null || w.index === posture) ? 'held' : null;
}, posture, { timeout: 90000 }).then((h) => h.jsonValue());

/** The wizard stays put while the brakes hold the finger: no capture, no next posture. */
async function assertHeld(page, finger) {
  const text = await page.locator('#wiz-held').textContent();
  assert.match(text, new RegExp(`^Force feedback is holding the ${finger} finger: brakes? engaged on ${finger}\\.`), text);
  assert.match(text, /Nothing is captured until the brakes release/);
  const at = await page.evaluate(() => ({ index: window.exoglove.wiz.index, n: window.exoglove.wiz.captures }));
  for (let i = 0; i < 8; i++) {
    await page.waitForTimeout(250);
    const now = await page.evaluate(() => {
      const w = window.exoglove.wiz;
      return { index: w.index, capturing: w.phase === 'capturing', held: !!w.held, button: document.querySelector('#wiz-capture').disabled };
    });
    assert.equal(now.index, at.index, 'no next posture while held');
    if (now.held) {
      assert.equal(now.capturing, false, 'no capture while held');
      assert.equal(now.button, true, '"Capture now" is disabled while held');
    }
  }
  return at;
}

test('the wizard calibrates one joint against the simulated device and shows E_max', async (t) => {
  await withDashboard('03-wizard', async (page) => {
    await connected(page);
    await page.waitForFunction(() => window.exoglove.state.info && window.exoglove.state.info.simulated === true);
    await page.selectOption('#wiz-finger', 'index');
    for (const kind of ['mp', 'dip']) await page.locator(`.wiz-joint[value="index.${kind}"]`).uncheck();
    await page.fill('#wiz-user', 'browser-test');
    await page.click('#wiz-start');
    // The stillness meter runs while the simulated user places the finger.
    await page.waitForSelector('#wiz-meter');
    await page.waitForFunction(() => /still|moving/.test(document.querySelector('#wiz-still')?.textContent || ''), null, { timeout: 15000 });
    // "Held still" is the server's definition: the page applies the
    // thresholds of /api/info (the pipeline's guided calibration's), not
    // constants of its own, and shows the limit it applies.
    const still = await page.evaluate(async () => ({
      served: (await (await fetch('/api/info')).json()).stillness,
      used: window.exoglove.state.info.stillness,
      limit: document.querySelector('#wiz-still').dataset.sdMaxDeg,
    }));
    assert.deepEqual(Object.keys(still.served).sort(), ['min_settle_ms', 'sd_max_deg', 'window_ms']);
    assert.deepEqual(still.used, still.served);
    assert.equal(Number(still.limit), still.served.sd_max_deg);
    // The meter's label names the limit it applies (whenever it has a figure).
    await page.waitForFunction((lim) => (document.querySelector('#wiz-still')?.textContent || '').includes('(limit ' + lim + '°)'),
      still.served.sd_max_deg.toFixed(3), { timeout: 15000 });
    const pauseAccepted = FORCE_EXPECTED && await page.waitForFunction(() => window.exoglove.wiz.forcePaused || window.exoglove.wiz.forceNote, null, { timeout: 15000 })
      .then(() => page.evaluate(() => window.exoglove.wiz.forcePaused));
    if (!EXTERNAL_CMD) assert.equal(pauseAccepted, true, 'the synthetic pipeline pauses force feedback for the wizard');
    if (pauseAccepted) {
      // Paused: no force, brakes released, and the force view says why.
      await page.waitForFunction(() => ['disabled', 'vented'].includes(document.querySelector('#force-card').dataset.mode) &&
        /^Paused while the calibration wizard runs/.test(document.querySelector('#force-banner').textContent) && !document.querySelector('#force-banner').hidden);
      assert.equal(await page.locator('#force-card').evaluate((e) => e.classList.contains('vented')), false, 'a pause is not an alarm');
    }
    if (FORCE_EXPECTED && EXTERNAL_CMD) {
      // A pipeline rendering a scene while the simulated user moves to the
      // block: if the virtual object's brakes catch the finger, the wizard
      // must refuse to capture (a posture held off the block would
      // calibrate a wrong geometry), and say so.
      const outcome = await wizardOutcome(page);
      if (outcome === 'held') {
        assert.equal(pauseAccepted, false, 'brakes hold the finger although the pipeline paused force feedback');
        await assertHeld(page, 'index');
        const note = page.locator('#wiz-force-note');
        if (await note.isVisible()) assert.match(await note.textContent(), /^Force feedback stays on during the calibration: /);
        await page.locator('#wizard-card').screenshot({ path: await screenshotPath('03-wizard-held-by-force-feedback') });
        t.diagnostic('force-feedback brakes hold the finger off the block: the wizard waits (the pipeline did not pause force feedback)');
        return;
      }
    }
    // Mid-way: the second posture's meter.
    await page.waitForFunction(() => window.exoglove.wiz.index >= 1 || document.querySelector('#wiz-results'), null, { timeout: 30000 });
    await page.waitForTimeout(300);
    await page.locator('#wizard-card').screenshot({ path: await screenshotPath('03-wizard-posture') });
    await page.waitForSelector('#wiz-results', { timeout: 90000 });
    const rows = await page.locator('#wiz-results tbody tr').evaluateAll((trs) => trs.map((tr) => tr.dataset.joint));
    assert.deepEqual(rows, ['index.pip']);
    const emaxText = await page.locator('#wiz-results tr[data-joint="index.pip"] .emax').textContent();
    assert.match(emaxText, /^\d+\.\d{3}°$/);
    const emax = parseFloat(emaxText);
    // Placement error 0.3 deg at most plus 0.1 deg noise on alpha: E_max is small but real.
    assert.ok(emax > 0 && emax < 1.5, `E_max ${emax}`);
    const residuals = await page.locator('#wiz-results tr[data-joint="index.pip"] td').nth(2).textContent();
    assert.equal(residuals.split('·').length, 4, 'one residual per posture');
    // The expected full-range error: estimated by the real pipeline (a Monte
    // Carlo on the calibrated linkage), absent from the synthetic server.
    const expected = await page.locator('#wiz-results tr[data-joint="index.pip"] .expected').textContent();
    if (EXTERNAL_CMD) {
      assert.match(expected, /^\d+\.\d{3}° \(90% < \d+\.\d{2}°\)$/);
      const e = parseFloat(expected);
      assert.ok(e > 0.05 && e < 1.5, `expected RMS ${e}`);
    } else {
      assert.equal(expected, '—');
    }
    // The request carried the four postures with captured samples.
    const sent = await page.evaluate(() => window.exoglove.wiz.captures['index.pip']);
    assert.deepEqual(sent.map((p) => p.theta_deg), [0, 30, 60, 90]);
    for (const p of sent) assert.ok(p.alpha_deg.length >= 30);
    // The new calibration arrives in hello and shows in the joint table.
    await page.waitForFunction(() => /calibrated/.test(document.querySelector('#angles tr[data-joint="index.pip"] .geom').textContent));
    await page.click('#wiz-save');
    await page.waitForSelector('#wiz-saved');
    assert.match(await page.locator('#wiz-saved').textContent(), /Profile saved to .*browser-test/);
    // Force feedback resumes once the wizard is done.
    if (pauseAccepted) await page.waitForFunction(() => document.querySelector('#force-card').dataset.mode === 'active', null, { timeout: 15000 });
  });
});

test('a reload reconnects and the stream resumes', async () => {
  await withDashboard('04-reload', async (page) => {
    await connected(page);
    await page.reload({ waitUntil: 'load' });
    await connected(page);
    const before = await page.evaluate(() => window.exoglove.state.samples);
    await page.waitForFunction((n) => window.exoglove.state.samples > n + 20, before);
    assert.equal(await page.evaluate(() => window.exoglove.state.hellos), 1, 'a hello on the new connection');
  });
});

test('the device going away is shown, the page keeps its view, and recovers', { skip: !!EXTERNAL_CMD && 'needs the synthetic server' }, async () => {
  await withDashboard('05-device-gone', async (page, server) => {
    await connected(page);
    server.send('disconnect');
    await page.waitForFunction(() => document.querySelector('#pill-device').textContent === 'device: disconnected');
    await page.waitForFunction(() => !document.querySelector('#banner').hidden && /Device disconnected/.test(document.querySelector('#banner').textContent));
    await page.waitForFunction(() => document.querySelector('#hand .finger').classList.contains('stale'));
    // The last pose stays on screen.
    assert.equal(await page.locator('#hand line.link').count(), 16);
    await screenshot(page, '05-device-gone-while-away');
    server.send('connect');
    await page.waitForFunction(() => document.querySelector('#pill-device').textContent === 'device: connected');
    await page.waitForFunction(() => document.querySelector('#banner').hidden);
    const n = await page.evaluate(() => window.exoglove.state.samples);
    await page.waitForFunction((m) => window.exoglove.state.samples > m + 20, n);
  });
});

test('the page reconnects with back-off when the server restarts', async () => {
  const first = await startServer();
  const { context, page, errors } = await newPage(browser);
  let second = null;
  try {
    await page.goto(first.url);
    await connected(page);
    await first.stop();
    await page.waitForFunction(() => /Lost the connection/.test(document.querySelector('#banner').textContent));
    // Between attempts the pill says offline (during one, connecting…; a
    // loaded machine may be in one by the time this reads it).
    await page.waitForFunction(() => document.querySelector('#pill-server').textContent === 'server: offline');
    assert.match(await page.locator('#banner').textContent(), /Lost the connection/);
    await page.waitForTimeout(1200); // a failed attempt or two, backing off
    await screenshot(page, '06-server-gone');
    second = await startServer(first.port);
    await page.waitForFunction(() => window.exoglove.state.connects >= 2, null, { timeout: 20000 });
    await connected(page);
    assert.equal(await page.evaluate(() => document.querySelector('#banner').hidden), true);
    // The restarted server has a new token, and the page took it up.
    const fresh = (await (await fetch(second.url)).text()).match(/name="exoglove-token" content="([0-9a-f]{32})"/)[1];
    await page.waitForFunction((t) => TOKEN === t, fresh, { timeout: 20000 });
    assert.deepEqual(errors, []);
  } finally {
    await screenshot(page, '06-server-back').catch(() => {});
    await context.close();
    await first.stop();
    if (second) await second.stop();
  }
});

test('the page\'s POSTs carry the run\'s token, and a POST without it is refused', async () => {
  await withDashboard('06b-token', async (page, server) => {
    await connected(page);
    const token = await page.evaluate(() => document.querySelector('meta[name="exoglove-token"]').content);
    assert.match(token, /^[0-9a-f]{32}$/);
    // A POST the page makes itself (the wizard's postJson), watched on the wire.
    const seen = page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/sim/release'));
    await page.evaluate(() => postJson('/api/sim/release', {}).catch(() => {}));
    const req = await seen;
    assert.equal(req.headers()['x-exoglove-token'], token, 'the page sends the token');
    const resp = await req.response();
    assert.notEqual(resp.status(), 403, 'the server accepts the page\'s token');
    // The same request without the token, or with another, from outside the page.
    const url = new URL('/api/sim/release', server.url).href;
    const bare = await fetch(url, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{}' });
    assert.equal(bare.status, 403);
    assert.match((await bare.json()).error, /X-Exoglove-Token/);
    const wrong = await fetch(url, { method: 'POST', headers: { 'Content-Type': 'application/json', 'X-Exoglove-Token': '0'.repeat(32) }, body: '{}' });
    assert.equal(wrong.status, 403);
    // And a foreign Host (a rebound DNS name) is refused whatever it carries.
    const http = await import('node:http');
    const u = new URL(server.url);
    const status = await new Promise((resolve, reject) => {
      const r = http.request({ host: u.hostname, port: u.port, path: '/', headers: { Host: 'evil.example:' + u.port } }, (res) => { res.resume(); resolve(res.statusCode); });
      r.on('error', reject);
      r.end();
    });
    assert.equal(status, 403);
  });
});

// ------------------------------------------------------------ design analysis

const DEG = 180 / Math.PI;

/** Pixels of a canvas matching `pred(r, g, b, a)`, within columns [x0, x1) as fractions of its width. */
const countPixels = (page, sel, predSrc, x0 = 0, x1 = 1) => page.evaluate(([sel, predSrc, x0, x1]) => {
  const pred = new Function('r', 'g', 'b', 'a', 'return ' + predSrc);
  const cv = document.querySelector(sel);
  const d = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
  let n = 0;
  const c0 = Math.floor(x0 * cv.width), c1 = Math.floor(x1 * cv.width);
  for (let y = 0; y < cv.height; y++) {
    for (let x = c0; x < c1; x++) {
      const i = 4 * (y * cv.width + x);
      if (pred(d[i], d[i + 1], d[i + 2], d[i + 3])) n++;
    }
  }
  return n;
}, [sel, predSrc, x0, x1]);
const BLUE_CURVE = 'a > 200 && Math.abs(r - 42) < 30 && Math.abs(g - 111) < 30 && Math.abs(b - 219) < 30';
// The out-of-reach shading: rgba(214, 69, 69, .1) with .35 hatching, on the
// canvas's transparent background (getImageData gives unpremultiplied colour).
const HATCH = 'a > 15 && Math.abs(r - 214) < 14 && Math.abs(g - 69) < 16 && Math.abs(b - 69) < 16';

/** The page's design figures (JS) at the CLI's rows, and the worst differences. */
async function compareWithRust(page, joint, rows) {
  return page.evaluate(([joint, rows]) => {
    const { designModel, designAt, state } = window.exoglove;
    const j = state.hello.joints.find((x) => x.name === joint);
    const m = designModel(j.h_mm, j.l1_mm);
    const worst = { alpha_deg: 0, k: 0, torque_per_newton_nmm: 0, missing: 0 };
    for (const row of rows) {
      const v = designAt(m, row.theta_deg * Math.PI / 180);
      if (!v) { worst.missing++; continue; }
      worst.alpha_deg = Math.max(worst.alpha_deg, Math.abs(v.alpha * 180 / Math.PI - row.alpha_deg));
      worst.k = Math.max(worst.k, Math.abs(v.k - row.k));
      worst.torque_per_newton_nmm = Math.max(worst.torque_per_newton_nmm, Math.abs(v.torque - row.torque_per_newton_nmm));
    }
    return worst;
  }, [joint, rows]);
}

const assertClose = (worst, what) => {
  assert.equal(worst.missing, 0, `${what}: the page calls reachable flexions out of reach`);
  // JS and Rust evaluate the same closed forms in f64: rounding-level agreement.
  assert.ok(worst.alpha_deg < 1e-9, `${what}: alpha differs by ${worst.alpha_deg} deg`);
  assert.ok(worst.k < 1e-9, `${what}: k differs by ${worst.k}`);
  assert.ok(worst.torque_per_newton_nmm < 1e-9, `${what}: torque differs by ${worst.torque_per_newton_nmm} N mm/N`);
};

/** The design table's rows as the page shows them: {theta: [alpha, k, torque]} text. */
const designTable = (page) => page.locator('#design-table tbody tr').evaluateAll((trs) => Object.fromEntries(trs.map((tr) => [tr.dataset.theta, [...tr.querySelectorAll('td')].slice(1).map((td) => td.textContent)])));

test('the design analysis shows k and the unit-force torque of hello\'s geometry, as exoglove_core computes them', async () => {
  ensureCli();
  await withDashboard('07-design', async (page) => {
    await connected(page);
    await page.waitForFunction(() => window.exoglove.design.model && window.exoglove.design.model.ok);
    const joints = await page.evaluate(() => window.exoglove.state.hello.joints);
    // Every joint of hello against `exoglove model` (the Rust model), 1 deg steps over 0..90.
    let pinned = 0;
    for (const j of joints) {
      const r = exogloveModel(j.l1_mm, j.h_mm, ['--table', '--step', '1']);
      if (r.status === 0) {
        assert.equal(r.json.rows.length, 91);
        assertClose(await compareWithRust(page, j.name, r.json.rows), j.name);
        pinned++;
        continue;
      }
      // A geometry that does not reach all of 0..90 deg: compare where it
      // reaches, and check that the page's reach is Rust's.
      const m = /reachable range \[(-?[\d.]+) deg, (-?[\d.]+) deg\]/.exec(r.stderr);
      assert.ok(m, `${j.name}: exoglove model failed: ${r.stderr}`);
      const reach = await page.evaluate((j) => { const m = window.exoglove.designModel(j.h_mm, j.l1_mm); return [m.thetaMin * 180 / Math.PI, m.thetaMax * 180 / Math.PI]; }, j);
      assert.ok(Math.abs(reach[0] - Number(m[1])) < 1e-4 && Math.abs(reach[1] - Number(m[2])) < 1e-4, `${j.name}: reach ${reach} vs Rust's ${m[1]}..${m[2]}`);
      pinned++;
    }
    assert.equal(pinned, joints.length);
    // The page shows index.pip (default) with its geometry and the figures of the Rust table.
    assert.equal(await page.locator('#design-joint').inputValue(), 'index.pip');
    const pip = joints.find((j) => j.name === 'index.pip');
    const rust = exogloveModel(pip.l1_mm, pip.h_mm, ['--table', '--step', '15']);
    assert.equal(rust.status, 0, rust.stderr);
    const shown = await designTable(page);
    for (const row of rust.json.rows) {
      const t = String(Math.round(row.theta_deg));
      assert.deepEqual(shown[t], [row.alpha_deg.toFixed(2) + '°', row.k.toFixed(3) + ' °/°', row.torque_per_newton_nmm.toFixed(2) + ' N·mm/N'], `index.pip at ${t} deg`);
    }
    const geom = await page.locator('#design-geom').textContent();
    assert.ok(geom.includes('l₁ ' + pip.l1_mm.toFixed(2) + ' mm'), geom);
    assert.ok(geom.includes('r₁ ' + rust.json.r1_mm.toFixed(2) + ' mm') && geom.includes('r₂ ' + rust.json.r2_mm.toFixed(2) + ' mm') && geom.includes('φ ' + rust.json.phi_deg.toFixed(2) + '°'), geom);
    assert.match(await page.locator('#design-reach').textContent(), /^Reaches the whole 0–90° range/);
    // Both curves are drawn, and nothing is hatched out of reach.
    for (const sel of ['#design-k', '#design-torque']) {
      const n = await countPixels(page, sel, BLUE_CURVE);
      assert.ok(n > 300, `${sel}: only ${n} curve pixels`);
      assert.equal(await countPixels(page, sel, HATCH), 0, `${sel}: hatched although everything is in reach`);
    }
    // The live flexion marker follows the joint.
    await page.waitForFunction(() => window.exoglove.state.lastGood['index.pip']);
    // Picking another joint shows its figures.
    await page.selectOption('#design-joint', 'index.mp');
    const mp = joints.find((j) => j.name === 'index.mp');
    const rustMp = exogloveModel(mp.l1_mm, mp.h_mm, ['--table', '--step', '15']);
    assert.equal(rustMp.status, 0, rustMp.stderr);
    const shownMp = await designTable(page);
    assert.deepEqual(shownMp['60'], [rustMp.json.rows[4].alpha_deg.toFixed(2) + '°', rustMp.json.rows[4].k.toFixed(3) + ' °/°', rustMp.json.rows[4].torque_per_newton_nmm.toFixed(2) + ' N·mm/N']);
    await page.selectOption('#design-joint', 'index.pip');
    await page.waitForTimeout(300);
    await page.locator('#design-card').screenshot({ path: await screenshotPath('07-design-card') });
  });
});

test('a recalibration redraws the design plots and marks where the linkage cannot reach', { skip: !!EXTERNAL_CMD && 'needs the synthetic server' }, async () => {
  ensureCli();
  await withDashboard('08-design-recalibrated', async (page, server) => {
    await connected(page);
    await page.waitForFunction(() => window.exoglove.design.model);
    const before = await page.evaluate(() => ({ redraws: window.exoglove.design.redraws, hellos: window.exoglove.state.hellos }));
    // phi = atan2(10, 30) + atan2(12, 10) = 68.63 deg < 90 deg: past phi the linkage stretches out and folds back.
    const h = [10, 30, 12, 10], l1 = 30;
    server.send(`geometry index.pip ${l1} ${h.join(',')}`);
    await page.waitForFunction((before) => window.exoglove.state.hellos > before.hellos && window.exoglove.design.redraws > before.redraws, before);
    const geom = await page.locator('#design-geom').textContent();
    assert.ok(geom.includes('h₁…h₄ 10.00, 30.00, 12.00, 10.00 mm') && geom.includes('calibrated'), geom);
    // The reach is Rust's: the CLI refuses a flexion past phi and names the same range.
    const phiDeg = (Math.atan2(10, 30) + Math.atan2(12, 10)) * DEG;
    const out = exogloveModel(l1, h, ['--theta', '80']);
    assert.equal(out.status, 2);
    const m = /reachable range \[(-?[\d.]+) deg, (-?[\d.]+) deg\]/.exec(out.stderr);
    assert.ok(m, out.stderr);
    const reach = await page.evaluate(() => [window.exoglove.design.model.thetaMin * 180 / Math.PI, window.exoglove.design.model.thetaMax * 180 / Math.PI]);
    assert.ok(Math.abs(reach[0] - Number(m[1])) < 1e-4 && Math.abs(reach[1] - Number(m[2])) < 1e-4, `page reach ${reach}, Rust ${m[1]}..${m[2]}`);
    assert.ok(Math.abs(reach[1] - phiDeg) < 1e-9);
    // Inside the reach, the values are Rust's, up to just short of phi.
    const rows = [];
    for (const t of [0, 10, 20, 30, 40, 50, 60, 65, 68]) {
      const r = exogloveModel(l1, h, ['--theta', String(t)]);
      assert.equal(r.status, 0, `theta ${t}: ${r.stderr}`);
      rows.push(r.json);
    }
    const worst = await compareWithRust(page, 'index.pip', rows);
    assert.equal(worst.missing, 0);
    assert.ok(worst.alpha_deg < 1e-9 && worst.k < 1e-8 && worst.torque_per_newton_nmm < 1e-8, JSON.stringify(worst));
    // The page marks 68.6..90 deg out of reach: the text, the table, the hatching.
    const reachText = await page.locator('#design-reach').textContent();
    assert.match(reachText, /^Out of reach: θ 68\.6°–90\.0° \(stretched/);
    assert.equal(await page.locator('#design-reach').getAttribute('class'), 'design-reach warn');
    const table = await designTable(page);
    assert.deepEqual(table['75'], ['out of reach']);
    assert.deepEqual(table['90'], ['out of reach']);
    assert.equal(table['60'][1], rows[6].k.toFixed(3) + ' °/°');
    // Plot x: 52 px margin left, 14 right; 68.6..90 deg is the right ~20 % of the plot.
    for (const sel of ['#design-k', '#design-torque']) {
      const w = await page.locator(sel).evaluate((c) => c.clientWidth);
      const xAt = (deg) => (52 + (deg / 90) * (w - 66)) / w;
      const hatched = await countPixels(page, sel, HATCH, xAt(70), xAt(89.5));
      const clear = await countPixels(page, sel, HATCH, xAt(1), xAt(67));
      assert.ok(hatched > 200, `${sel}: ${hatched} hatched pixels past phi`);
      assert.equal(clear, 0, `${sel}: hatching inside the reach`);
    }
    // The previous geometry stays as a dashed reference.
    assert.equal(await page.locator('#design-prev-legend').isVisible(), true);
    assert.ok(await page.evaluate(() => window.exoglove.design.prevCurve.filter(([, v]) => v).length === 181));
    await page.waitForTimeout(300);
    await page.locator('#design-card').screenshot({ path: await screenshotPath('08-design-out-of-reach') });
  });
});

// ------------------------------------------------------------ force feedback

/** The force view as drawn, and the message it was drawn from, read together. */
const forceView = (page) => page.evaluate(() => {
  const f = window.exoglove.force.shown;
  const rows = [...document.querySelectorAll('#force .f-row')].map((r) => ({
    joint: r.dataset.joint,
    brake: r.querySelector('.brake').textContent,
    braked: r.classList.contains('braked'),
    set: r.querySelector('.set-v').textContent,
    meas: r.querySelector('.meas-v').textContent,
    pressure: r.querySelector('.f-p').textContent,
    setWidth: parseFloat(r.querySelector('.fill.set').style.width),
    measWidth: parseFloat(r.querySelector('.fill.meas').style.width),
  }));
  return {
    msg: f && JSON.parse(JSON.stringify(f)),
    rows,
    scale: window.exoglove.force.scale,
    mode: document.querySelector('#force-mode').textContent,
    chips: [...document.querySelectorAll('#force-contacts .chip')].map((c) => c.textContent),
    contactsText: document.querySelector('#force-contacts').textContent,
    cardMode: document.querySelector('#force-card').dataset.mode,
    banner: document.querySelector('#force-banner').hidden ? null : document.querySelector('#force-banner').textContent,
    vented: document.querySelector('#force-card').classList.contains('vented'),
    border: getComputedStyle(document.querySelector('#force-card')).borderTopColor,
  };
});

const newtons = (x) => (Math.abs(x) < 0.005 ? '0.00' : x.toFixed(2)) + ' N';

/** Every number on the force view is the message's, with its unit. */
function assertForceViewMatches(v) {
  const f = v.msg;
  assert.ok(f, 'a force message was drawn');
  assert.equal(v.mode, f.mode);
  assert.deepEqual(v.rows.map((r) => r.joint), f.joints);
  assert.deepEqual(v.chips, f.contacts);
  if (!f.contacts.length) assert.equal(v.contactsText, 'no contact');
  f.joints.forEach((n, i) => {
    const r = v.rows[i];
    assert.equal(r.set, 'set ' + newtons(f.setpoint_n[i]), n);
    assert.equal(r.meas, 'meas ' + newtons(f.measured_n[i]), n);
    assert.equal(r.pressure, f.pressure_kpa[i].toFixed(1) + ' kPa', n);
    assert.equal(r.braked, f.braked[i], n);
    assert.equal(r.brake, f.braked[i] ? 'braked' : 'free', n);
    const pct = (x) => Math.max(0, Math.min(100, (100 * x) / v.scale));
    assert.ok(Math.abs(r.setWidth - pct(f.setpoint_n[i])) < 0.01, `${n}: set bar ${r.setWidth}% for ${f.setpoint_n[i]} N of ${v.scale} N`);
    assert.ok(Math.abs(r.measWidth - pct(f.measured_n[i])) < 0.01, `${n}: measured bar ${r.measWidth}% for ${f.measured_n[i]} N`);
  });
}

test('the force-feedback view shows set-points, measured force, pressure, brakes and contact, and follows the grasp', async (t) => {
  await withDashboard('09-force', async (page) => {
    await connected(page);
    if (!FORCE_EXPECTED) {
      // A pipeline without --force-feedback: the view says so.
      await page.waitForFunction(() => document.querySelector('#force-card').dataset.mode === 'off');
      assert.match(await page.locator('#force-off').textContent(), /^Force feedback off/);
      return;
    }
    // A grasp: some joint braked in contact and pulling more than 1 N.
    await page.waitForFunction(() => {
      const f = window.exoglove.force.shown;
      return f && f.mode === 'active' && f.contacts.length > 0 && f.setpoint_n.some((s, i) => f.braked[i] && s > 1);
    }, null, { timeout: 30000 });
    const v = await forceView(page);
    assertForceViewMatches(v);
    assert.equal(v.cardMode, 'active');
    assert.equal(v.banner, null);
    assert.equal(v.vented, false);
    await page.locator('#force-card').screenshot({ path: await screenshotPath('09-force-grasp') });
    // It updates with the stream: the strongest joint's figures change, and
    // every redraw still matches its message.
    const f = v.msg;
    const strongest = f.joints[f.setpoint_n.indexOf(Math.max(...f.setpoint_n))];
    const seen = new Set();
    const renders = await page.evaluate(() => window.exoglove.force.renders);
    // Meanwhile, log the force state of every sample message the page
    // receives, stamped with its capture time (the stream's clock, ms), so
    // that neither the count nor the timing depends on how often this
    // machine runs the page's timers.
    await page.evaluate(() => {
      window.__forceLog = [];
      const st = window.exoglove.state;
      let latest = st.latest;
      Object.defineProperty(st, 'latest', {
        configurable: true,
        get: () => latest,
        set: (m) => {
          latest = m;
          const g = m && m.force;
          if (g) window.__forceLog.push([m.capture_ns / 1e6, g.setpoint_n, g.measured_n, g.pressure_kpa, g.braked]);
        },
      });
    });
    // Twenty redraws checked against their messages, and until the strongest
    // joint has shown four different figures (a generous deadline: the
    // machine may be slow, the stream is what has to move).
    for (let i = 0; i < 20 || (seen.size < 4 && i < 240); i++) {
      await page.waitForTimeout(250);
      const w = await forceView(page);
      assertForceViewMatches(w);
      const r = w.rows.find((x) => x.joint === strongest);
      seen.add(r.set + ' ' + r.meas);
    }
    assert.ok(seen.size >= 4, `${strongest} showed only ${[...seen].join(' | ')}`);
    await page.waitForFunction((r0) => window.exoglove.force.renders > r0 + 20, renders, { timeout: 60000 });
    // At least 4 s of the stream's own time (the wall-clock deadline is generous).
    await page.waitForFunction(() => {
      const l = window.__forceLog;
      return l.length > 1 && l[l.length - 1][0] - l[0][0] >= 4000;
    }, null, { timeout: 60000 });
    const log = await page.evaluate(() => {
      const st = window.exoglove.state;
      const latest = st.latest;
      delete st.latest;
      st.latest = latest;
      return window.__forceLog;
    });
    const spanMs = log[log.length - 1][0] - log[0][0];
    assert.ok(spanMs >= 4000, `the force log spans only ${spanMs} ms of stream time`);
    // Plausible physics over those 4 s or more (two grasps or more): set-points
    // within the limit (with the loop's 1.5x command headroom); where a
    // muscle holds more than 2 N steadily (set-point within 0.1 N of its
    // value 60 ms before: while it ramps at up to 150 N/s the 30 ms pressure
    // lag leaves the measured force newtons behind), the measured force
    // tracks it (median ratio within 15 %) and the pressure is the McKibben
    // muscle's few kPa per newton.
    const ratios = { meas: [], kpa: [] };
    let j = 0;
    log.forEach(([t, set, meas, kpa, braked], k) => {
      while (j + 1 < k && log[j + 1][0] <= t - 60) j++;
      const before = log[j][0] <= t - 60 ? log[j] : null;
      for (let i = 0; i < set.length; i++) {
        assert.ok(set[i] >= 0 && set[i] <= 15 * 1.5, `${f.joints[i]}: set-point ${set[i]} N`);
        assert.ok(Math.abs(meas[i]) < 30, `${f.joints[i]}: measured ${meas[i]} N`);
        if (set[i] > 2 && before && Math.abs(set[i] - before[1][i]) < 0.1) {
          ratios.meas.push(meas[i] / set[i]);
          ratios.kpa.push(kpa[i] / set[i]);
        }
        // The synthetic loop pulls only on braked joints.
        if (!EXTERNAL_CMD && !braked[i]) assert.equal(set[i], 0, `${f.joints[i]}: pulls with its brake free`);
      }
    });
    const median = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];
    t.diagnostic(`${log.length} force states; steady joint samples above 2 N: ${ratios.meas.length}; measured / set-point median ${median(ratios.meas)}; pressure median ${median(ratios.kpa)} kPa/N`);
    assert.ok(ratios.meas.length >= 20, `only ${ratios.meas.length} steady joint samples above 2 N`);
    assert.ok(Math.abs(median(ratios.meas) - 1) < 0.15, `measured / set-point: median ${median(ratios.meas)} of ${ratios.meas.length}`);
    assert.ok(median(ratios.kpa) > 3 && median(ratios.kpa) < 10, `pressure per newton: median ${median(ratios.kpa)} kPa/N`);
    // Over the grasp cycle the hand lets go: no contact and no force at some point.
    await page.waitForFunction(() => {
      const f = window.exoglove.force.shown;
      return f && f.contacts.length === 0 && f.setpoint_n.every((s) => s === 0) && document.querySelector('#force-contacts').textContent === 'no contact';
    }, null, { timeout: 30000 });
    assertForceViewMatches(await forceView(page));
  });
});

test('force-feedback modes: vented is highlighted, stale warns, off says so', { skip: !!EXTERNAL_CMD && 'needs the synthetic server' }, async () => {
  await withDashboard('10-force-modes', async (page, server) => {
    await connected(page);
    await page.waitForFunction(() => window.exoglove.force.shown && window.exoglove.force.shown.mode === 'active');
    server.send('force vented');
    await page.waitForFunction(() => document.querySelector('#force-card').dataset.mode === 'vented');
    let v = await forceView(page);
    assertForceViewMatches(v);
    assert.equal(v.mode, 'vented');
    assert.equal(v.vented, true);
    assert.equal(v.border, 'rgb(214, 69, 69)', 'the card is outlined red');
    assert.match(v.banner, /^Vented: every muscle vented and every brake released/);
    for (const r of v.rows) {
      assert.equal(r.set, 'set 0.00 N');
      assert.equal(r.pressure, '0.0 kPa');
      assert.equal(r.brake, 'free');
    }
    const modeBg = await page.locator('#force-mode').evaluate((e) => getComputedStyle(e).backgroundColor);
    assert.equal(modeBg, 'rgb(214, 69, 69)');
    await page.locator('#force-card').screenshot({ path: await screenshotPath('10-force-vented') });
    server.send('force stale');
    await page.waitForFunction(() => document.querySelector('#force-card').dataset.mode === 'stale');
    v = await forceView(page);
    assert.equal(v.vented, false);
    assert.match(v.banner, /^Stale: no sensor sample for 20 ms/);
    server.send('force off');
    await page.waitForFunction(() => document.querySelector('#force-card').dataset.mode === 'off');
    assert.match(await page.locator('#force-off').textContent(), /^Force feedback off: the samples carry no force state/);
    assert.equal(await page.locator('#force-mode').textContent(), 'off');
    assert.equal(await page.locator('#force .f-row').count(), 0);
    await page.locator('#force-card').screenshot({ path: await screenshotPath('10-force-off') });
    server.send('force active');
    await page.waitForFunction(() => document.querySelector('#force-card').dataset.mode === 'active');
    assert.equal(await page.locator('#force .f-row').count(), 8);
    assertForceViewMatches(await forceView(page));
  });
});

test('the wizard never captures a finger that force-feedback brakes hold, and goes on once they release', { skip: !!EXTERNAL_CMD && 'needs the synthetic server' }, async () => {
  await withDashboard('11-wizard-held', async (page, server) => {
    await connected(page);
    await page.waitForFunction(() => window.exoglove.state.info && window.exoglove.force.shown);
    // A pipeline that cannot pause force feedback: the ball's brakes catch
    // the index finger on its way to the 60 deg block (the MP joint touches
    // at 43.5 deg, the PIP at 51.8 deg), not on the 0 and 30 deg ones.
    server.send('force-pause deny');
    await page.selectOption('#wiz-finger', 'index');
    for (const kind of ['mp', 'dip']) await page.locator(`.wiz-joint[value="index.${kind}"]`).uncheck();
    await page.click('#wiz-start');
    await page.waitForFunction(() => !document.querySelector('#wiz-force-note').hidden);
    assert.match(await page.locator('#wiz-force-note').textContent(), /^Force feedback stays on during the calibration: force-pause deny/);
    assert.equal(await wizardOutcome(page, 2), 'held');
    const at = await assertHeld(page, 'index');
    assert.equal(at.index, 2, 'held at the 60 deg posture');
    assert.match(await page.locator('#wiz-held').textContent(), /index\.mp.*\(in contact with ball\)/);
    const captured = await page.evaluate(() => window.exoglove.wiz.captures['index.pip'].map((p) => p.theta_deg));
    assert.deepEqual(captured, [0, 30]);
    await page.locator('#wizard-card').screenshot({ path: await screenshotPath('11-wizard-held-card') });
    // Force feedback off: the brakes release, the wizard goes on and calibrates well.
    server.send('force off');
    await page.waitForSelector('#wiz-results', { timeout: 60000 });
    assert.equal(await page.locator('#wiz-held').count(), 0);
    const emax = parseFloat(await page.locator('#wiz-results tr[data-joint="index.pip"] .emax').textContent());
    assert.ok(emax > 0 && emax < 1.5, `E_max ${emax}`);
    assert.deepEqual(await page.evaluate(() => window.exoglove.wiz.captures['index.pip'].map((p) => p.theta_deg)), [0, 30, 60, 90]);
  });
});

test('the skeleton view draws both hands from above and from the side', async () => {
  await withDashboard('12-skeleton', async (page) => {
    await connected(page);
    assert.equal(await page.locator('#skeleton-card').isHidden(), true, 'no skeleton yet: no card');
    // Two hands of straight fingers along -Z, the left the right mirrored (x -> -x).
    const hands = {};
    for (const hand of ['right', 'left']) {
      const sx = hand === 'right' ? 1 : -1;
      const joints = [
        { name: 'palm', position_m: [0, 0, -0.045] },
        { name: 'wrist', position_m: [0, 0, 0] },
      ];
      const fingers = { thumb: [-0.045, -0.04], index: [-0.02, 0], middle: [0, 0], ring: [0.019, 0], little: [0.036, 0] };
      for (const [f, [x, y]] of Object.entries(fingers)) {
        const parts = f === 'thumb' ? ['metacarpal', 'proximal', 'distal', 'tip'] : ['metacarpal', 'proximal', 'intermediate', 'distal', 'tip'];
        parts.forEach((p, k) => joints.push({ name: `${f}_${p}`, position_m: [sx * x, y, -0.02 - 0.03 * k] }));
      }
      for (const j of joints) Object.assign(j, { orientation_xyzw: [0, 0, 0, 1], radius_m: 0.008, measured: j.name.startsWith('index') });
      hands[hand] = { space: 'openxr', handedness: hand, joints };
    }
    assert.equal(hands.right.joints.length, 26);
    await page.evaluate((hands) => {
      for (const sk of Object.values(hands)) onSample(Object.assign({}, window.exoglove.state.latest, { skeleton: sk }));
    }, hands);
    await page.waitForFunction(() => {
      const d = window.exogloveSkeleton.skel.lastDraw;
      return d && d.chains === 20;
    });
    assert.equal(await page.locator('#skeleton-card').isVisible(), true);
    const d = await page.evaluate(() => window.exogloveSkeleton.skel.lastDraw);
    // 2 views x 2 hands x (4 fingers x 6 points + the thumb's 5).
    assert.deepEqual(d, { views: 2, chains: 20, joints: 116 });
    // Ink where each hand's index tip projects, in both views; the thumbs on their own sides.
    const seen = await page.evaluate(() => {
      const c = document.querySelector('#skeleton');
      const ctx = c.getContext('2d');
      const dpr = window.devicePixelRatio || 1;
      const pw = c.clientWidth / 2, h = c.clientHeight;
      const { skel, skeletonProject } = window.exogloveSkeleton;
      const out = {};
      for (const hand of ['left', 'right']) {
        const J = skel.hands[hand].joints;
        for (const [k, v] of [[0, 'top'], [1, 'side']]) {
          const [x, y] = skeletonProject(v, J.index_tip.position_m, pw, h);
          const px = ctx.getImageData(Math.round((k * pw + x) * dpr) - 2, Math.round(y * dpr) - 2, 5, 5).data;
          let ink = 0;
          for (let i = 3; i < px.length; i += 4) ink = Math.max(ink, px[i]);
          out[`${hand}-${v}`] = ink;
        }
        out[`${hand}-thumb-x`] = skeletonProject('top', J.thumb_tip.position_m, pw, h)[0];
      }
      out.mid = skeletonProject('top', [0, 0, 0], pw, h)[0]; // the wrist's x
      return out;
    });
    for (const k of ['left-top', 'left-side', 'right-top', 'right-side']) assert.ok(seen[k] > 0, `${k}: no ink (${JSON.stringify(seen)})`);
    assert.ok(seen['right-thumb-x'] < seen.mid && seen['left-thumb-x'] > seen.mid, JSON.stringify(seen));
  });
});

// Two simulated gloves in one `exoglove run --hands` (with the skeleton and
// force feedback): one dashboard, one stream, both hands. Run once, in the
// synthetic server's pass (it starts the CLI itself).
test('two gloves: the dashboard shows both hands\' joints, force state and skeletons, and acts on the hand it names', { skip: !!EXTERNAL_CMD && 'runs in the synthetic pass' }, async () => {
  const cli = ensureCli();
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'exoglove-hands-'));
  const file = path.join(dir, 'hands.toml');
  fs.writeFileSync(file, '[[hand]]\nhand = "left"\ndevice = "sim"\n\n[[hand]]\nhand = "right"\ndevice = "sim"\n');
  const cmd = `exec '${cli}' run --hands '${file}' --skeleton openxr --force-feedback --profile-dir '${dir}' --port $PORT`;
  try {
    await withDashboard('13-two-hands', async (page, server) => {
      // Both hands calibrate themselves first (a debug build, a loaded machine).
      await page.waitForFunction(() => {
        const by = window.exogloveHands.hands.by;
        return ['left', 'right'].every((h) => by[h] && by[h].hello && by[h].samples > 5);
      }, null, { timeout: 180000 });
      assert.equal(await page.locator('#hands-card').isVisible(), true);
      assert.deepEqual(await page.locator('#hands .hand-col').evaluateAll((els) => els.map((e) => e.dataset.hand)), ['left', 'right']);
      // Every joint of each hand, under its prefixed name, as the stream names them.
      for (const h of ['left', 'right']) {
        const rows = await page.locator(`#hands .hand-col[data-hand="${h}"] tbody tr`).evaluateAll((els) => els.map((e) => e.dataset.joint));
        assert.ok(rows.length >= 8 && rows.every((n) => n.startsWith(h + '.')), `${h}: ${rows}`);
        assert.ok(rows.includes(`${h}.index.pip`), `${h}: ${rows}`);
      }
      // Both update: each hand's device time advances and its index PIP
      // shows different values (a generous deadline, no count of ticks).
      const t0 = await page.evaluate(() => Object.fromEntries(['left', 'right'].map((h) => [h, window.exogloveHands.hands.by[h].latest.device_time_us])));
      await page.waitForFunction((t0) => ['left', 'right'].every((h) => window.exogloveHands.hands.by[h].latest.device_time_us > t0[h]), t0, { timeout: 60000 });
      for (const h of ['left', 'right']) {
        const seen = new Set();
        const sel = `#hands .hand-col[data-hand="${h}"] tr[data-joint="${h}.index.pip"] .theta`;
        for (let i = 0; i < 240 && seen.size < 3; i++) {
          const text = await page.locator(sel).textContent();
          if (/^-?\d+\.\d °$/.test(text)) seen.add(text);
          await page.waitForTimeout(250);
        }
        assert.ok(seen.size >= 3, `${h}.index.pip showed only ${[...seen]}`);
      }
      // Each hand's force state (force feedback runs on both).
      for (const h of ['left', 'right']) {
        await page.waitForFunction((h) => {
          const e = document.querySelector(`#hands .hand-col[data-hand="${h}"] .hand-force-mode`);
          return e && e.dataset.mode && e.dataset.mode !== 'off';
        }, h, { timeout: 60000 });
        const cell = await page.locator(`#hands .hand-col[data-hand="${h}"] tr[data-joint="${h}.index.pip"] .hand-force`).textContent();
        assert.match(cell, /set .* N · meas .* N/, `${h}: ${cell}`);
      }
      // The skeleton view draws both hands.
      await page.waitForFunction(() => {
        const { skel } = window.exogloveSkeleton;
        return skel.hands.left && skel.hands.right && skel.lastDraw && skel.lastDraw.chains === 20;
      }, null, { timeout: 60000 });
      assert.equal(await page.locator('#skeleton-card').isVisible(), true);
      // The single-hand views show the picked hand under plain names; pick the left one.
      await page.locator('#hands-pick button[data-hand="left"]').click();
      await page.waitForFunction(() => window.exogloveHands.hands.selected === 'left' && window.exoglove.state.hello
        && window.exoglove.state.hello.joints.every((j) => !j.name.includes('left.')) && window.exoglove.state.samples > 0);
      await page.waitForFunction(() => /°$/.test((document.querySelector('#angles tr[data-joint="index.pip"] .theta') || {}).textContent || ''), null, { timeout: 60000 });
      // Each single-hand card names the hand it shows and acts on.
      for (const id of ['hand-card', 'wizard-card', 'force-card']) {
        assert.equal(await page.locator(`#${id} h2 .hand-badge`).textContent(), 'left hand', id);
      }
      // Picking the other hand (calibrated before it was shown) is no
      // recalibration: the design view draws no "before" curve; back on the
      // left hand, a "before" curve can only be the left hand's own
      // geometry before its calibration, never the right hand's.
      await page.locator('#hands-pick button[data-hand="right"]').click();
      await page.waitForFunction(() => window.exogloveHands.hands.selected === 'right' && window.exoglove.state.hello);
      const [left, right] = await page.evaluate(() => ['left', 'right'].map((x) =>
        JSON.stringify(window.exogloveHands.hands.by[x].hello.joints.find((j) => j.name.endsWith('index.pip')).h_mm)));
      assert.notEqual(left, right, 'the two simulated hands calibrate to different geometries');
      assert.equal(await page.evaluate(() => design.prevCurve), null, 'after picking the right hand');
      assert.equal(await page.locator('#design-prev-legend').isHidden(), true);
      await page.locator('#hands-pick button[data-hand="left"]').click();
      await page.waitForFunction(() => window.exogloveHands.hands.selected === 'left' && window.exoglove.state.hello);
      const before = await page.evaluate(() => { const p = design.prev[designKey('index.pip')]; return p ? JSON.stringify(p.h) : null; });
      assert.notEqual(before, right, 'the left hand\'s "before" curve is not the right hand\'s geometry');
      // The page's requests name the picked hand (with the token); from
      // outside the page, one naming no hand is refused naming the hands,
      // and one without the token is refused.
      assert.equal(await page.evaluate(() => postJson('/api/sim/release', {}).then(() => 'ok', (e) => e.message)), 'ok');
      const token = await page.evaluate(() => TOKEN);
      const post = async (p, withToken) => {
        const r = await fetch(server.url + p.slice(1), { method: 'POST', headers: Object.assign({ 'Content-Type': 'application/json' }, withToken ? { 'X-Exoglove-Token': token } : {}), body: '{}' });
        return [r.status, await r.text()];
      };
      const none = await post('/api/sim/release', true);
      assert.equal(none[0], 400, none[1]);
      assert.match(none[1], /hand=left.*hand=right/);
      assert.equal((await post('/api/sim/release?hand=left', false))[0], 403);
      assert.equal((await post('/api/sim/release?hand=right', true))[0], 200);
    }, cmd);
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
});
