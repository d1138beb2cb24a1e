// exoglove dashboard: The WebSocket connection (reconnect with jittered back-off) and the hello, status and sample messages.
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

// ------------------------------------------------------------- connection

let ws = null;
let backoffMs = 500;
let reconnectAt = 0;
let attempts = 0;

function connect() {
  const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws?max_rate_hz=' + WS_MAX_RATE_HZ;
  attempts += 1;
  reconnectAt = 0;
  try {
    ws = new WebSocket(url);
  } catch (e) {
    scheduleReconnect();
    return;
  }
  setPill('#pill-server', 'wait', 'server: connecting…');
  ws.onopen = () => {
    state.wsOpen = true;
    state.clockOffset = null;
    state.connects += 1;
    backoffMs = 500;
    attempts = 0;
    setPill('#pill-server', 'ok', 'server: connected');
    // The server may have restarted with a new token.
    if (state.connects > 1) refreshToken();
    fetchInfo();
    updateBanner();
  };
  ws.onmessage = (ev) => {
    let msg;
    try { msg = JSON.parse(ev.data); } catch (e) { return; }
    // A two-glove run's messages name their hand (js/hands.js).
    if (msg.hand !== undefined) handsOnMessage(msg);
    else if (msg.type === 'sample') onSample(msg);
    else if (msg.type === 'status') onStatus(msg);
    else if (msg.type === 'hello') onHello(msg);
  };
  ws.onclose = () => {
    const was = state.wsOpen;
    state.wsOpen = false;
    if (was) setPill('#pill-device', 'wait', 'device: unknown');
    if (was || attempts > 0) scheduleReconnect();
  };
  ws.onerror = () => { /* onclose follows */ };
}

function scheduleReconnect() {
  if (reconnectAt) return;
  // Exponential back-off with jitter, 0.5 s up to 8 s.
  const delay = backoffMs * (0.8 + 0.4 * Math.random());
  backoffMs = Math.min(backoffMs * 2, 8000);
  reconnectAt = performance.now() + delay;
  setPill('#pill-server', 'bad', 'server: offline');
  updateBanner();
  setTimeout(connect, delay);
}

async function fetchInfo() {
  try {
    const r = await fetch('/api/info');
    if (r.ok) state.info = await r.json();
  } catch (e) { /* shown by the connection state */ }
  renderWizard();
}

function setPill(sel, kind, text) {
  const el = $(sel);
  el.className = 'pill pill-' + kind;
  el.textContent = text;
}

// --------------------------------------------------------------- messages

function onHello(h) {
  const oldNames = state.hello ? state.hello.joints.map((j) => j.name).join() : '';
  state.hello = h;
  state.hellos += 1;
  const names = h.joints.map((j) => j.name);
  names.forEach((n, i) => { state.colors[n] = PALETTE[i % PALETTE.length]; });
  if (names.join() !== oldNames) {
    const byFinger = new Map();
    for (const j of h.joints) {
      const [finger] = splitName(j.name);
      if (!byFinger.has(finger)) byFinger.set(finger, []);
      byFinger.get(finger).push(j);
    }
    state.fingers = [...byFinger].map(([finger, joints]) => ({
      finger,
      joints: joints.slice().sort((a, b) => (KIND_ORDER[splitName(a.name)[1]] ?? 9) - (KIND_ORDER[splitName(b.name)[1]] ?? 9)),
    }));
    if (state.selected.size === 0 || ![...state.selected].every((n) => names.includes(n))) {
      state.selected = new Set(names.filter((n) => n.startsWith('index.')));
      if (state.selected.size === 0 && names.length) state.selected.add(names[0]);
    }
    buildHand();
    buildTable();
    renderWizard();
  }
  updateGeometryTags();
  designOnHello(h);
  const dev = [h.device_id ? 'device ' + h.device_id : null, h.firmware ? 'firmware ' + h.firmware : null].filter(Boolean).join(' · ');
  $('#device-id').textContent = dev;
  $('#foot-version').textContent = 'exoglove ' + h.software_version + ' · schema ' + h.schema_version;
  dirty = true;
}

function onStatus(s) {
  state.status = s;
  if (s.connected) setPill('#pill-device', 'ok', 'device: connected');
  else setPill('#pill-device', 'bad', 'device: disconnected');
  $('#pill-rate').textContent = fmt(s.rate_hz, 0) + ' Hz';
  const c = $('#st-connected');
  c.textContent = s.connected ? 'connected' : 'disconnected';
  c.className = s.connected ? 'ok' : 'bad';
  $('#st-rate').textContent = fmt(s.rate_hz, 1) + ' Hz';
  $('#st-drops').textContent = String(s.drops);
  $('#st-corrupt').textContent = String(s.corrupt_frames);
  $('#st-latency').textContent = fmtUs(s.latency_p50_us) + ' / ' + fmtUs(s.latency_p99_us) + ' / ' + fmtUs(s.latency_max_us);
  $('#st-reconnects').textContent = String(s.reconnects);
  $('#st-note').textContent = s.note || '–';
  updateBanner();
}

function fmtUs(us) {
  if (!Number.isFinite(us)) return '–';
  return us >= 1000 ? (us / 1000).toFixed(2) + ' ms' : us.toFixed(0) + ' µs';
}

// The stream's timeline: each sample's capture time (host clock, ns since
// the epoch) mapped onto this page's clock with the smallest offset seen,
// so plots and the stillness meter follow the device's timing, not the
// network's jitter.
function streamTime(m) {
  const cap = m.capture_ns / 1e6;
  const now = performance.now();
  const d = now - cap;
  if (state.clockOffset === null || d < state.clockOffset || d > state.clockOffset + 2000) state.clockOffset = d;
  return Math.min(now, cap + state.clockOffset);
}

function onSample(m) {
  const now = streamTime(m);
  state.latest = m;
  state.samples += 1;
  state.lastSampleAt = performance.now();
  state.rxTimes.push(state.lastSampleAt);
  for (const [name, v] of Object.entries(m.joints)) {
    if (v.ok) state.lastGood[name] = { theta: v.theta_rad, alpha: v.alpha_rad };
    let hist = state.history[name];
    if (!hist) hist = state.history[name] = [];
    hist.push([now, v.ok ? v.theta_rad * DEG : NaN]);
    const cut = now - PLOT_WINDOW_MS - 1000;
    if (hist.length > 64 && hist[0][0] < cut) {
      let k = 0;
      while (k < hist.length && hist[k][0] < cut) k++;
      hist.splice(0, k);
    }
  }
  wizardOnSample(m, now);
  skeletonOnSample(m);
  dirty = true;
}

function updateBanner() {
  const b = $('#banner');
  if (!state.wsOpen) {
    const secs = reconnectAt ? Math.max(0, (reconnectAt - performance.now()) / 1000) : 0;
    b.className = 'banner bad';
    b.textContent = state.connects === 0 && !reconnectAt
      ? 'Connecting to the exoglove server…'
      : 'Lost the connection to the exoglove server; reconnecting' + (secs > 0.05 ? ' in ' + secs.toFixed(1) + ' s.' : '…') + ' The page keeps its last view.';
    b.hidden = false;
  } else if (state.status && !state.status.connected) {
    b.className = 'banner warn';
    b.textContent = 'Device disconnected' + (state.status.note ? ': ' + state.status.note : '') + '. Showing the last pose; the pipeline reconnects by itself.';
    b.hidden = false;
  } else {
    b.hidden = true;
  }
}
