// exoglove dashboard: The force-feedback state of each sample: set-points, measured forces, brakes.
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

// ------------------------------------------------------------------ force

// Full scale of the force bars: the default force limit of a muscle
// (ForceSettings, 15 N); raised in 5 N steps if a value exceeds it.
const FORCE_SCALE_N = 15;
const FORCE_MODES = {
  active: 'the scene drives the muscles',
  disabled: 'the force loop is off; no force is commanded',
  stale: 'no sensor sample for 20 ms: zero force, brakes released',
  vented: 'every muscle vented and every brake released (sensor fault, watchdog trip, stop or lost link)',
};
const force = { names: '', rows: {}, scale: FORCE_SCALE_N, shown: null, renders: 0 };

function buildForceRows(names) {
  const root = $('#force');
  root.innerHTML = '';
  force.rows = {};
  for (const n of names) {
    const row = document.createElement('div');
    row.className = 'f-row';
    row.dataset.joint = n;
    row.innerHTML =
      '<div class="f-name">' + esc(n) + '<span class="brake" title="brake chamber">brake</span></div>' +
      '<div class="f-bars"><div class="bar" title="set-point"><div class="fill set"></div></div><div class="bar" title="measured"><div class="fill meas"></div></div></div>' +
      '<div class="f-vals"><span class="set-v">–</span><span class="meas-v">–</span></div>' +
      '<div class="f-p" title="pressure commanded to the muscle">–</div>';
    root.appendChild(row);
    force.rows[n] = {
      row,
      brake: row.querySelector('.brake'),
      set: row.querySelector('.fill.set'),
      meas: row.querySelector('.fill.meas'),
      setV: row.querySelector('.set-v'),
      measV: row.querySelector('.meas-v'),
      p: row.querySelector('.f-p'),
    };
  }
  force.names = names.join();
}

function forceN(x) {
  return Number.isFinite(x) ? (Math.abs(x) < 0.005 ? '0.00' : x.toFixed(2)) + ' N' : '–';
}

function renderForce() {
  const card = $('#force-card');
  const modeEl = $('#force-mode');
  const banner = $('#force-banner');
  const m = state.latest;
  const f = m && m.force;
  const stale = !state.wsOpen || (state.status && !state.status.connected) || performance.now() - state.lastSampleAt > 1500;
  card.classList.toggle('stale', !!(m && stale));
  if (!f) {
    force.shown = null;
    force.names = '';
    card.dataset.mode = m ? 'off' : 'waiting';
    card.classList.remove('vented');
    modeEl.className = 'mode mode-off';
    modeEl.textContent = m ? 'off' : 'waiting';
    $('#force-contacts').textContent = '';
    banner.hidden = true;
    $('#force-scale').textContent = '';
    $('#force-card .force-legend').hidden = true;
    $('#force').innerHTML = m
      ? '<p class="force-off" id="force-off"><b>Force feedback off</b>: the samples carry no force state. Start the pipeline with <code>exoglove run --force-feedback</code> to render a virtual scene through the muscles and brakes.</p>'
      : '<p class="muted" id="force-off">Waiting for the stream…</p>';
    return;
  }
  if (f.joints.join() !== force.names) buildForceRows(f.joints);
  $('#force-card .force-legend').hidden = false;
  const mode = FORCE_MODES[f.mode] ? f.mode : 'unknown';
  card.dataset.mode = mode;
  // Disabled or vented because the wizard paused it: expected, not an alarm.
  const paused = wiz.forcePaused && (mode === 'disabled' || mode === 'vented');
  card.classList.toggle('vented', mode === 'vented' && !paused);
  modeEl.className = 'mode mode-' + mode;
  modeEl.textContent = f.mode;
  modeEl.title = FORCE_MODES[mode] || 'mode ' + f.mode;
  if (paused) {
    banner.className = 'force-banner warn';
    banner.textContent = 'Paused while the calibration wizard runs: no force, brakes released.';
    banner.hidden = false;
  } else if (mode === 'vented' || mode === 'stale') {
    banner.className = 'force-banner ' + (mode === 'vented' ? 'bad' : 'warn');
    banner.textContent = (mode === 'vented' ? 'Vented: ' : 'Stale: ') + FORCE_MODES[mode] + '.';
    banner.hidden = false;
  } else {
    banner.hidden = true;
  }
  $('#force-contacts').innerHTML = (f.contacts.length
    ? 'in contact: ' + f.contacts.map((c) => '<span class="chip">' + esc(c) + '</span>').join(' ')
    : '<span class="muted">no contact</span>') +
    // The application holding the glove's haptics (docs/haptics.md), if any.
    (f.holder ? ' <span class="chip holder" id="force-holder" title="the application commanding the force feedback">held by ' + esc(f.holder) + '</span>' : '');
  let peak = 0;
  f.setpoint_n.concat(f.measured_n).forEach((x) => { if (Number.isFinite(x)) peak = Math.max(peak, x); });
  // (A reading a hair above the limit, sensor noise, does not rescale.)
  force.scale = Math.max(force.scale, Math.ceil(Math.max(0, peak - 0.25) / 5) * 5, FORCE_SCALE_N);
  const pct = (x) => (Number.isFinite(x) ? Math.max(0, Math.min(100, (100 * x) / force.scale)) : 0).toFixed(2) + '%';
  f.joints.forEach((n, i) => {
    const r = force.rows[n];
    const braked = !!f.braked[i];
    r.row.classList.toggle('braked', braked);
    r.brake.textContent = braked ? 'braked' : 'free';
    // Who commands the joint: idle, scene, client, vented or stale.
    const jm = f.joint_mode && f.joint_mode[i];
    r.row.dataset.source = jm || '';
    r.row.title = jm ? 'commanded by: ' + jm : '';
    r.set.style.width = pct(f.setpoint_n[i]);
    r.meas.style.width = pct(f.measured_n[i]);
    r.setV.textContent = 'set ' + forceN(f.setpoint_n[i]);
    r.measV.textContent = 'meas ' + forceN(f.measured_n[i]);
    r.p.textContent = Number.isFinite(f.pressure_kpa[i]) ? f.pressure_kpa[i].toFixed(1) + ' kPa' : '–';
  });
  $('#force-scale').textContent = 'bars 0–' + force.scale + ' N';
  force.shown = f;
  force.renders += 1;
}
