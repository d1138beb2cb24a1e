// exoglove dashboard: The calibration wizard: block postures, "held still" as the server defines it, capture and fit.
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

// ----------------------------------------------------------------- wizard

const wiz = {
  step: 'setup',          // setup | posture | solving | result
  finger: null,
  joints: [],             // names being calibrated
  user: 'demo',
  index: 0,               // posture index
  phase: 'waiting',       // placing | waiting | capturing
  placeError: null,
  buf: {},                // joint -> [[device_ms, alpha_deg]] for stillness
  spans: {},              // joint -> its buffer spans the whole window
  placedAt: null,         // device time (ms) of the first sample after the placement
  metric: null,           // {ready, sd, limit, settled, still}
  capture: null,          // {n, alpha: {joint: [deg]}}
  captures: {},           // joint -> [{theta_deg, alpha_deg}]
  result: null,
  error: null,
  saved: null,
  note: null,
  token: 0,               // invalidates async steps after a cancel
  held: null,             // {joints, contacts} while force-feedback brakes hold the finger
  forcePaused: false,     // the pipeline paused force feedback for the wizard
  forceNote: null,        // why it could not
  pauseTimer: null,       // renews the pause
};

function simulated() { return !!(state.info && state.info.simulated); }

function blockThetaDeg(name, blockDeg) {
  const kind = splitName(name)[1];
  return kind === 'dip' ? dipFromPip(blockDeg / DEG) * DEG : blockDeg;
}

function renderWizard() {
  const root = $('#wizard');
  if (!state.hello) { root.innerHTML = '<p class="muted">Waiting for the stream…</p>'; return; }
  if (wiz.step === 'setup') return renderSetup(root);
  const steps = POSTURES_DEG.map((b, i) => {
    const cls = wiz.step !== 'posture' || i < wiz.index ? 'done' : i === wiz.index ? 'active' : '';
    return '<div class="step ' + cls + '">' + (i + 1) + ' · block ' + b + '°</div>';
  }).join('') + '<div class="step ' + (wiz.step === 'result' ? 'done' : wiz.step === 'solving' ? 'active' : '') + '">solve</div>';
  let body = '';
  if (wiz.step === 'posture') {
    const b = POSTURES_DEG[wiz.index];
    const dip = wiz.joints.filter((n) => splitName(n)[1] === 'dip');
    body =
      '<p class="instruction" id="wiz-instruction">Posture ' + (wiz.index + 1) + ' of ' + POSTURES_DEG.length + ': put the ' + esc(wiz.finger) + ' finger on the block at ' + b + '°</p>' +
      '<p class="hint">' + (simulated() ? 'Simulated device: the simulated user places the finger. ' : 'Rest the finger on the block and hold still; capture starts by itself once the finger is still. ') +
      (dip.length ? 'DIP follows the PIP posture: ' + fmt(blockThetaDeg(dip[0], b)) + '° (Eq 16).' : '') + '</p>' +
      '<div class="wiz-row"><span class="meter-name" title="how much the link angles spread over the stillness window; the mark is the limit">motion</span><div class="meter" id="wiz-meter"><div class="fill" id="wiz-meter-fill"></div><div class="mark" style="left:' + (100 / METER_FULL_X_LIMIT) + '%"></div></div>' +
      '<span class="meter-label" id="wiz-still">stillness: measuring…</span></div>' +
      '<div class="wiz-row"><span class="meter-name">capture</span><div class="progress"><div class="fill" id="wiz-progress"></div></div></div>' +
      '<p class="hint" id="wiz-phase"></p>' +
      '<div class="msg err" id="wiz-held" hidden></div>' +
      '<div class="msg warn" id="wiz-force-note" hidden></div>' +
      '<div class="wiz-row"><button id="wiz-capture">Capture now</button><button id="wiz-cancel">Cancel</button></div>';
  } else if (wiz.step === 'solving') {
    body = '<p class="instruction">Solving the calibration of ' + wiz.joints.map(esc).join(', ') + '…</p>';
  } else if (wiz.step === 'result' && wiz.result) {
    body = renderResult();
  } else if (wiz.step === 'result') {
    body = '<div class="wiz-row"><button class="primary" id="wiz-retry">Try the solve again</button><button id="wiz-restart">Start over</button></div>';
  }
  if (wiz.error) body += '<div class="msg err" id="wiz-error">' + esc(wiz.error) + '</div>';
  root.innerHTML = '<div class="steps">' + steps + '</div>' + body;
  const on = (id, f) => { const e = document.getElementById(id); if (e) e.addEventListener('click', f); };
  on('wiz-capture', () => startCapture(true));
  on('wiz-cancel', cancelWizard);
  on('wiz-restart', cancelWizard);
  on('wiz-save', saveProfile);
  on('wiz-retry', solve);
  updateMeter();
}

function renderSetup(root) {
  const fingers = state.fingers.map((f) => f.finger);
  if (!wiz.finger || !fingers.includes(wiz.finger)) wiz.finger = fingers.includes('index') ? 'index' : fingers[0];
  const f = state.fingers.find((x) => x.finger === wiz.finger);
  const checks = f ? f.joints.map((j) => {
    const kind = splitName(j.name)[1];
    return '<label><input type="checkbox" class="wiz-joint" value="' + esc(j.name) + '" checked> ' + esc(kind.toUpperCase()) + '</label>';
  }).join('') : '';
  root.innerHTML =
    '<p class="hint">Pick a finger, then step through the block postures 0°, 30°, 60° and 90°. At each one the wizard waits until the finger is still, captures the link angles α, and at the end solves for the linkage geometry and shows the error E<sub>max</sub> per joint.' +
    (simulated() ? ' <b>Simulated device:</b> the simulated user places the fingers, so it runs unattended.' : '') + '</p>' +
    '<div class="wiz-row"><label>Finger <select id="wiz-finger">' + fingers.map((n) => '<option' + (n === wiz.finger ? ' selected' : '') + '>' + esc(n) + '</option>').join('') + '</select></label>' +
    '<span>Joints ' + checks + '</span>' +
    '<label>User <input type="text" id="wiz-user" value="' + esc(wiz.user) + '" size="12" maxlength="64"></label>' +
    '<button class="primary" id="wiz-start">Start calibration</button></div>' +
    (wiz.error ? '<div class="msg err">' + esc(wiz.error) + '</div>' : '');
  $('#wiz-finger').addEventListener('change', (ev) => { wiz.finger = ev.target.value; renderWizard(); });
  $('#wiz-user').addEventListener('input', (ev) => { wiz.user = ev.target.value; });
  $('#wiz-start').addEventListener('click', () => {
    const joints = [...document.querySelectorAll('.wiz-joint')].filter((c) => c.checked).map((c) => c.value);
    if (!joints.length) { wiz.error = 'Tick at least one joint.'; renderWizard(); return; }
    startWizard(joints);
  });
}

function renderResult() {
  const r = wiz.result;
  const rows = Object.entries(r.joints).map(([name, fit]) => {
    const grade = fit.e_max_deg < 0.5 ? 'good' : fit.e_max_deg < 1 ? 'fair' : 'poor';
    return '<tr data-joint="' + esc(name) + '"><td>' + esc(name) + '</td><td class="emax ' + grade + '">' + fmt(fit.e_max_deg, 3) + '°</td>' +
      '<td>' + fit.residuals_deg.map((x) => (x >= 0 ? '+' : '') + fmt(x, 3)).join(' · ') + '</td>' +
      '<td>' + fit.h_mm.map((x) => fmt(x, 2)).join(' · ') + '</td>' +
      '<td>' + fmt(fit.r1_mm, 2) + '</td><td>' + fmt(fit.r2_mm, 2) + '</td><td>' + fmt(fit.phi_deg, 2) + '°</td>' +
      '<td class="expected">' + (Number.isFinite(fit.expected_rms_deg)
        ? fmt(fit.expected_rms_deg, 3) + '°' + (Number.isFinite(fit.expected_rms_p90_deg) ? ' (90% &lt; ' + fmt(fit.expected_rms_p90_deg, 2) + '°)' : '')
        : '—') + '</td></tr>';
  }).join('');
  return '<p class="instruction" id="wiz-done">Calibration of the ' + esc(wiz.finger) + ' finger done.</p>' +
    '<table class="results" id="wiz-results"><thead><tr><th>joint</th><th>E<sub>max</sub></th><th>residual at ' + POSTURES_DEG.join(' / ') + '° (deg)</th><th>h₁ · h₂ · h₃ · h₄ (mm)</th><th>r₁ (mm)</th><th>r₂ (mm)</th><th>φ</th><th title="median full-range RMS error of 100 simulated sessions of this protocol on the calibrated linkage, finger placed within 0.5° (sd) of each block">expected RMS, 0–90°</th></tr></thead><tbody>' + rows + '</tbody></table>' +
    '<p class="hint">h₁…h₄ is one point of the family of geometries that fit the postures equally well; r₁, r₂ and φ are what the data determine. The residuals at the blocks do not say how wrong θ is between them: the expected RMS does (a Monte Carlo of the same protocol, placement sd 0.5°).</p>' +
    '<div class="wiz-row"><button class="primary" id="wiz-save">Save profile for “' + esc(wiz.user) + '”</button><button id="wiz-restart">Calibrate another finger</button></div>' +
    (wiz.saved ? '<div class="msg ok" id="wiz-saved">Profile saved to <code>' + esc(wiz.saved) + '</code></div>' : '');
}

function startWizard(joints) {
  wiz.token += 1;
  wiz.joints = joints;
  wiz.captures = {};
  for (const n of joints) wiz.captures[n] = [];
  wiz.result = null;
  wiz.error = null;
  wiz.saved = null;
  wiz.step = 'posture';
  wiz.index = 0;
  wiz.held = null;
  wiz.forceNote = null;
  startForcePause();
  beginPosture();
}

// Force feedback and the block: a virtual object's brakes would hold the
// finger off the block, so the wizard asks the pipeline to pause force
// feedback (a lease it renews while it runs: a page that goes away cannot
// leave it off) and, whether or not the pipeline can, never captures while
// a brake of the finger is engaged (wizardOnSample).
// (`exoglove run --force-feedback` accepts leases up to 60 s; a pipeline
// without force feedback answers Ok.)
const FORCE_PAUSE_S = 30;
const FORCE_PAUSE_RENEW_MS = 10000;

async function startForcePause() {
  stopForcePause(false);
  const token = wiz.token;
  const ask = async () => {
    if (token !== wiz.token) return;
    try {
      await postJson('/api/force/pause', { for_s: FORCE_PAUSE_S });
      wiz.forcePaused = true;
      wiz.forceNote = null;
      renderForce();
    } catch (e) {
      // Refused (the pipeline cannot pause): no point asking again.
      wiz.forcePaused = false;
      wiz.forceNote = e.message;
      if (wiz.pauseTimer) clearInterval(wiz.pauseTimer);
      wiz.pauseTimer = null;
    }
  };
  if (!(state.latest && state.latest.force)) return; // no force feedback in the stream
  wiz.pauseTimer = setInterval(ask, FORCE_PAUSE_RENEW_MS);
  await ask();
}

function stopForcePause(resume = true) {
  if (wiz.pauseTimer) clearInterval(wiz.pauseTimer);
  wiz.pauseTimer = null;
  if (resume && wiz.forcePaused) postJson('/api/force/pause', { for_s: 0 }).catch(() => {});
  wiz.forcePaused = false;
}

// The finger's joints whose brakes hold them in this sample.
function heldByForce(m) {
  const f = m.force;
  if (!f || !wiz.finger) return [];
  return f.joints.filter((n, i) => f.braked[i] && splitName(n)[0] === wiz.finger);
}

async function beginPosture() {
  const token = wiz.token;
  resetStillness();
  wiz.capture = null;
  wiz.metric = null;
  wiz.phase = 'waiting';
  renderWizard();
  if (simulated()) {
    wiz.phase = 'placing';
    setPhase('The simulated user is placing the finger on the block…');
    try {
      await postJson('/api/sim/place', { block_deg: POSTURES_DEG[wiz.index] });
    } catch (e) {
      if (token !== wiz.token) return;
      wiz.error = 'Could not place the simulated finger: ' + e.message;
      renderWizard();
      return;
    }
    if (token !== wiz.token) return;
    resetStillness();
    wiz.phase = 'waiting';
  }
  setPhase('Waiting for the finger to be still…');
}

function setPhase(text) {
  const e = document.getElementById('wiz-phase');
  if (e) e.textContent = text;
}

function wizardOnSample(m, now) {
  if (wiz.step !== 'posture' || wiz.phase === 'placing') return;
  const held = heldByForce(m);
  if (held.length) {
    // The finger rests on a virtual object, not on the block.
    wiz.held = { joints: held, contacts: m.force.contacts.slice(), since: wiz.held ? wiz.held.since : performance.now() };
    if (wiz.phase === 'capturing') {
      wiz.capture = null;
      wiz.phase = 'waiting';
      const p = document.getElementById('wiz-progress');
      if (p) p.style.width = '0%';
    }
    setPhase('Waiting for the force-feedback brakes to release…');
    return;
  }
  if (wiz.held) {
    wiz.held = null;
    setPhase('Waiting for the finger to be still…');
  }
  pushStillness(m);
  const metric = stillness(m.device_time_us / 1000);
  wiz.metric = metric;
  if (wiz.phase === 'capturing') {
    if (metric.ready && !(metric.sd < metric.limit)) {
      wiz.capture = null;
      wiz.phase = 'waiting';
      setPhase('The finger moved during the capture; hold it still on the block…');
      return;
    }
    for (const n of wiz.joints) {
      const v = m.joints[n];
      // alpha is the sensor's reading; it is usable even where theta is
      // not (nominal geometry out of reach), but 0 marks a faulted channel.
      if (v && Number.isFinite(v.alpha_rad) && v.alpha_rad > 0) wiz.capture.alpha[n].push(v.alpha_rad * DEG);
    }
    wiz.capture.n += 1;
    const p = document.getElementById('wiz-progress');
    if (p) p.style.width = (100 * wiz.capture.n / CAPTURE_SAMPLES) + '%';
    if (wiz.capture.n >= CAPTURE_SAMPLES) finishCapture();
    return;
  }
  if (metric.still) startCapture(false);
}

// "Held still", as the server defines it (exoglove_live::guided::Stillness,
// sent in /api/info): every joint's alpha has a standard deviation below
// sd_max_deg over the last window_ms of samples (device time; the samples
// span the whole window), and min_settle_ms have passed since the
// placement. The finger's figure is its worst joint's.
function stillnessDef() { return state.info && state.info.stillness; }

function resetStillness() {
  wiz.buf = {};
  wiz.spans = {};
  wiz.placedAt = null;
}

function pushStillness(m) {
  const def = stillnessDef();
  if (!def) return;
  const t = m.device_time_us / 1000;
  if (wiz.placedAt === null) wiz.placedAt = t;
  for (const n of wiz.joints) {
    const v = m.joints[n];
    if (!v) continue;
    let b = wiz.buf[n];
    // A device clock that went back (the device restarted) starts afresh.
    if (!b || (b.length && t < b[b.length - 1][0])) { b = wiz.buf[n] = []; wiz.spans[n] = false; }
    b.push([t, v.alpha_rad * DEG]);
    while (b.length && t - b[0][0] > def.window_ms) { b.shift(); wiz.spans[n] = true; }
  }
}

function stillness(now) {
  const def = stillnessDef();
  if (!def) return { ready: false, sd: 0, limit: NaN, settled: false, still: false };
  let sd = 0, ready = wiz.joints.length > 0;
  for (const n of wiz.joints) {
    const b = wiz.buf[n] || [];
    if (!wiz.spans[n] || b.length < 2) { ready = false; continue; }
    const k = b.length;
    let sy = 0;
    for (const [, y] of b) sy += y;
    const my = sy / k;
    let ss = 0;
    for (const [, y] of b) ss += (y - my) * (y - my);
    const s = Math.sqrt(ss / (k - 1));
    if (s > sd) sd = s;
  }
  const settled = wiz.placedAt !== null && now - wiz.placedAt >= def.min_settle_ms;
  return { ready, sd, limit: def.sd_max_deg, settled, still: ready && sd < def.sd_max_deg && settled };
}

function updateMeter() {
  const fill = document.getElementById('wiz-meter-fill');
  const label = document.getElementById('wiz-still');
  const btn = document.getElementById('wiz-capture');
  if (!fill || !label) return;
  const m = wiz.metric;
  const fresh = performance.now() - state.lastSampleAt < 500;
  if (wiz.held) {
    fill.style.width = '0%';
    label.textContent = 'stillness: – (held by force feedback)';
  } else if (!m || !m.ready || !fresh) {
    fill.style.width = '0%';
    label.textContent = !fresh ? 'stillness: no data from the device' : 'stillness: measuring…';
  } else {
    fill.style.width = Math.min(100, 100 * m.sd / (METER_FULL_X_LIMIT * m.limit)) + '%';
    fill.classList.toggle('still', m.still);
    label.textContent = (m.still ? 'still' : 'moving') + ' · α sd ' + fmt(m.sd, 3) + '° (limit ' + fmt(m.limit, 3) + '°)';
  }
  if (btn) btn.disabled = wiz.phase !== 'waiting' || !fresh || !!wiz.held;
  const held = document.getElementById('wiz-held');
  if (held) {
    held.hidden = !wiz.held;
    if (wiz.held) {
      held.textContent = 'Force feedback is holding the ' + wiz.finger + ' finger: brake' + (wiz.held.joints.length > 1 ? 's' : '') + ' engaged on ' +
        wiz.held.joints.join(', ') + (wiz.held.contacts.length ? ' (in contact with ' + wiz.held.contacts.join(', ') + ')' : '') +
        ', so it cannot rest on the block. Nothing is captured until the brakes release; calibrate with force feedback off (exoglove run without --force-feedback).';
    }
  }
  const note = document.getElementById('wiz-force-note');
  if (note) {
    note.hidden = !wiz.forceNote;
    if (wiz.forceNote) note.textContent = 'Force feedback stays on during the calibration: ' + wiz.forceNote + '.';
  }
  label.dataset.still = m && m.still ? '1' : '0';
  const def = stillnessDef();
  if (def) label.dataset.sdMaxDeg = String(def.sd_max_deg);
}

function startCapture(manual) {
  if (wiz.step !== 'posture' || wiz.phase !== 'waiting') return;
  wiz.phase = 'capturing';
  wiz.capture = { n: 0, alpha: {} };
  for (const n of wiz.joints) wiz.capture.alpha[n] = [];
  setPhase((manual ? 'Capturing' : 'Still: capturing') + ' ' + CAPTURE_SAMPLES + ' samples…');
}

function finishCapture() {
  const b = POSTURES_DEG[wiz.index];
  for (const n of wiz.joints) {
    const alpha = wiz.capture.alpha[n];
    if (!alpha.length) {
      wiz.error = n + ': no valid alpha samples at the ' + b + '° posture (sensor fault?).';
      wiz.phase = 'waiting';
      wiz.capture = null;
      renderWizard();
      return;
    }
    wiz.captures[n].push({ theta_deg: blockThetaDeg(n, b), alpha_deg: alpha });
  }
  wiz.capture = null;
  wiz.error = null;
  if (wiz.index + 1 < POSTURES_DEG.length) {
    wiz.index += 1;
    beginPosture();
  } else {
    solve();
  }
}

async function solve() {
  const token = wiz.token;
  wiz.step = 'solving';
  wiz.error = null;
  renderWizard();
  try {
    const joints = {};
    for (const n of wiz.joints) joints[n] = wiz.captures[n];
    const r = await postJson('/api/calibrate', { joints });
    if (token !== wiz.token) return;
    wiz.result = r;
    wiz.step = 'result';
  } catch (e) {
    if (token !== wiz.token) return;
    wiz.step = 'result';
    wiz.result = null;
    wiz.error = 'Calibration failed: ' + e.message;
  }
  if (simulated()) postJson('/api/sim/release', {}).catch(() => {});
  stopForcePause();
  renderWizard();
}

async function saveProfile() {
  try {
    const r = await postJson('/api/profile', { user: wiz.user });
    wiz.saved = r.path;
    wiz.error = null;
  } catch (e) {
    wiz.error = 'Saving the profile failed: ' + e.message;
  }
  renderWizard();
}

function cancelWizard() {
  wiz.token += 1;
  stopForcePause();
  if (wiz.step === 'posture' && simulated()) postJson('/api/sim/release', {}).catch(() => {});
  wiz.step = 'setup';
  wiz.error = null;
  wiz.capture = null;
  renderWizard();
}

async function postJson(url, body) {
  const headers = { 'Content-Type': 'application/json' };
  headers[TOKEN_HEADER] = TOKEN;
  // In a two-glove run the request names the hand the page shows (js/hands.js).
  const r = await fetch(withHand(url), { method: 'POST', headers, body: JSON.stringify(body) });
  let data = null;
  try { data = await r.json(); } catch (e) { /* not JSON */ }
  if (!r.ok) throw new Error((data && data.error) || ('HTTP ' + r.status));
  return data;
}
