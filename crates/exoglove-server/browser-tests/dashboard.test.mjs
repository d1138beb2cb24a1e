// Browser tests of the exoglove dashboard in real headless Chromium.
// Run with scripts/browser-tests (it installs Chromium and builds the server).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { EXTERNAL_CMD, launchBrowser, linkageGolden, newPage, screenshot, screenshotPath, startServer } from './harness.mjs';

let browser;
before(async () => { browser = await launchBrowser(); });
after(async () => { if (browser) await browser.close(); });

/** Runs `body(page, server)` with a fresh server and page; always screenshots and cleans up. */
async function withDashboard(name, body) {
  const server = await startServer();
  const { context, page, errors } = await newPage(browser);
  try {
    await page.goto(server.url, { waitUntil: 'load' });
    await body(page, server);
    assert.deepEqual(errors, [], 'no errors in the page');
  } catch (e) {
    e.message += '\n--- server output (last 3000 characters) ---\n' + server.log().slice(-3000);
    throw e;
  } finally {
    await screenshot(page, name).catch(() => {});
    await context.close();
    await server.stop();
  }
}

// A pipeline that calibrates itself before streaming needs longer than the synthetic server.
const STREAM_TIMEOUT_MS = EXTERNAL_CMD ? 90000 : 20000;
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
    const seen = new Set();
    for (let i = 0; i < 6; i++) {
      const text = await thetaText(page, 'index.pip');
      assert.match(text, /^-?\d+\.\d °$/, 'theta in degrees with its unit');
      seen.add(text);
      await page.waitForTimeout(250);
    }
    assert.ok(seen.size >= 3, `index.pip showed only ${[...seen]} over 1.5 s`);
    // The hand's drawing moves too: the PIP link's end points change.
    const pos = () => page.locator('#hand line.link[data-joint="index.pip"]').first().getAttribute('x2');
    const x0 = await pos();
    await page.waitForTimeout(400);
    assert.notEqual(await pos(), x0);
    // The rolling plot has the selected joints' colours in it.
    await page.waitForTimeout(1500);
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

test('the wizard calibrates one joint against the simulated device and shows E_max', async () => {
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
    // Mid-way: the second posture's meter.
    await page.waitForFunction(() => window.exoglove.wiz.index >= 1, null, { timeout: 30000 });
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
    // The request carried the four postures with captured samples.
    const sent = await page.evaluate(() => window.exoglove.wiz.captures['index.pip']);
    assert.deepEqual(sent.map((p) => p.theta_deg), [0, 30, 60, 90]);
    for (const p of sent) assert.ok(p.alpha_deg.length >= 30);
    // The new calibration arrives in hello and shows in the joint table.
    await page.waitForFunction(() => /calibrated/.test(document.querySelector('#angles tr[data-joint="index.pip"] .geom').textContent));
    await page.click('#wiz-save');
    await page.waitForSelector('#wiz-saved');
    assert.match(await page.locator('#wiz-saved').textContent(), /Profile saved to .*browser-test/);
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
    assert.equal(await page.locator('#pill-server').textContent(), 'server: offline');
    await page.waitForTimeout(1200); // a failed attempt or two, backing off
    await screenshot(page, '06-server-gone');
    second = await startServer(first.port);
    await page.waitForFunction(() => window.exoglove.state.connects >= 2, null, { timeout: 20000 });
    await connected(page);
    assert.equal(await page.evaluate(() => document.querySelector('#banner').hidden), true);
    assert.deepEqual(errors, []);
  } finally {
    await screenshot(page, '06-server-back').catch(() => {});
    await context.close();
    await first.stop();
    if (second) await second.stop();
  }
});
