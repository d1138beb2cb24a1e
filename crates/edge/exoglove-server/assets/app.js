// exoglove dashboard: plain JavaScript, no build step, no dependencies.
//
// Data: one WebSocket at /ws (hello, then status and sample messages, JSON;
// angles in radians on the wire, shown here in degrees). The wizard's POSTs
// go to /api/*. Everything here must work offline.
//
// Views: the live hand and its linkages, the joint-angle table, a rolling
// plot, the device status, the calibration wizard, the force-feedback state
// of each sample (`force`), and the design analysis (k and the unit-force
// torque over theta) of hello's geometry.
'use strict';
(() => {
  const DEG = 180 / Math.PI;
  const SVGNS = 'http://www.w3.org/2000/svg';
  const KIND_ORDER = { mp: 0, pip: 1, dip: 2 };
  const DEFAULT_PHALANX_MM = { mp: 44, pip: 26, dip: 18 };
  const BONE_WIDTH_MM = { mp: 15, pip: 13, dip: 11 };
  const PALETTE = ['#2a6fdb', '#e8590c', '#1f9d55', '#9c36b5', '#d6336c', '#0c8599', '#5c7cfa', '#b08900'];
  const PLOT_WINDOW_MS = 10000;
  const WS_MAX_RATE_HZ = 120;
  // Wizard.
  const POSTURES_DEG = [0, 30, 60, 90];
  // "Held still" is the server's definition (GET /api/info, `stillness`:
  // window_ms, sd_max_deg, min_settle_ms), the one guided calibration uses;
  // the page holds no thresholds of its own.
  const CAPTURE_SAMPLES = 40;
  const METER_FULL_X_LIMIT = 5;      // the motion meter's full scale, in multiples of the limit

  const $ = (sel) => document.querySelector(sel);
  const esc = (s) => String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));
  const fmt = (x, d = 1) => (Number.isFinite(x) ? x.toFixed(d) : '–');

  // ---------------------------------------------------------------- geometry

  // The linkage points O1, A, B, C of one joint in its proximal frame (mm):
  // x along the proximal bone towards the joint, y away from the palm, O1 at
  // the origin. The same construction as exoglove_core's
  // Geometry::linkage_points: A = (-h2, h1), C = R(-theta) (h4, h3), B the
  // apex of the isosceles triangle |AB| = |BC| = l1 on the side away from O1.
  // Returns null when the linkage cannot close (|AC| > 2 l1).
  function linkagePoints(h, l1, theta) {
    const [h1, h2, h3, h4] = h;
    const A = [-h2, h1];
    const s = Math.sin(theta), c = Math.cos(theta);
    const C = [h4 * c + h3 * s, -h4 * s + h3 * c];
    const mid = [(A[0] + C[0]) / 2, (A[1] + C[1]) / 2];
    const d = [C[0] - A[0], C[1] - A[1]];
    const ac = Math.hypot(d[0], d[1]);
    if (!(ac <= 2 * l1)) return null;
    const alpha = 2 * Math.asin(Math.min(1, ac / (2 * l1)));
    const height = l1 * Math.cos(alpha / 2);
    let n = ac > 0 ? [-d[1] / ac, d[0] / ac] : [0, 1];
    if (n[0] * mid[0] + n[1] * mid[1] < 0) n = [-n[0], -n[1]];
    return { O1: [0, 0], A, B: [mid[0] + height * n[0], mid[1] + height * n[1]], C, alpha };
  }

  // Eq 16 (Lee and Rim), angles in radians: the DIP flexion that goes with a
  // PIP flexion, used for the DIP posture on the block.
  function dipFromPip(pipRad) {
    return 0.46 * pipRad + 0.083 * pipRad * pipRad;
  }

  function splitName(name) {
    const i = name.lastIndexOf('.');
    return i < 0 ? [name, name] : [name.slice(0, i), name.slice(i + 1)];
  }

  // ------------------------------------------------------------------- state

  const state = {
    hello: null,
    status: null,
    info: null,
    latest: null,           // last sample message
    lastGood: {},           // joint -> {theta, alpha} of its last valid reading
    wsOpen: false,
    connects: 0,            // successful WebSocket opens
    hellos: 0,
    samples: 0,
    lastSampleAt: 0,        // performance.now() of the last sample
    rxTimes: [],            // receipt times over the last second
    clockOffset: null,      // page clock minus capture clock, ms
    history: {},            // joint -> [[t_ms, theta_deg]]
    selected: new Set(),
    colors: {},
    fingers: [],            // [{finger, joints: [JointInfo]}]
  };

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
      fetchInfo();
      updateBanner();
    };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch (e) { return; }
      if (msg.type === 'sample') onSample(msg);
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

  // ------------------------------------------------------------------- hand

  const hand = { fingers: [] };

  function el(tag, attrs, parent) {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  }

  function phalanxMm(finger, kind) {
    const p = state.hello && state.hello.phalanx_mm && state.hello.phalanx_mm[finger];
    const v = p && p[kind];
    return Number.isFinite(v) && v > 0 ? v : DEFAULT_PHALANX_MM[kind] || 20;
  }

  // One SVG per finger, in mm: world x to the right (along the extended
  // finger), world y up (dorsal); screen y = -world y.
  function buildHand() {
    const root = $('#hand');
    root.textContent = '';
    hand.fingers = [];
    for (const f of state.fingers) {
      const box = document.createElement('div');
      box.className = 'finger';
      box.dataset.finger = f.finger;
      root.appendChild(box);
      const svg = el('svg', { viewBox: '-52 -70 172 178', role: 'img', 'aria-label': f.finger + ' finger' }, box);
      const values = document.createElement('div');
      values.className = 'finger-values';
      box.appendChild(values);
      el('text', { x: -48, y: -60, class: 'f-title' }, svg).textContent = f.finger;
      el('line', { x1: -46, y1: 0, x2: 0, y2: 0, class: 'palm', 'stroke-width': 18 }, svg);
      const bones = el('g', {}, svg);
      const links = el('g', {}, svg);
      const labels = el('g', {}, svg);
      const joints = f.joints.map((info) => {
        const kind = splitName(info.name)[1];
        const w = BONE_WIDTH_MM[kind] || 11;
        const j = {
          info, kind,
          edge: el('line', { class: 'bone-edge', 'stroke-width': w + 1.6 }, bones),
          bone: el('line', { class: 'bone', 'stroke-width': w }, bones),
          jc: el('circle', { r: 2.6, class: 'jc' }, links),
          vA: el('line', { class: 'virtual' }, links),
          vC: el('line', { class: 'virtual' }, links),
          postA: el('line', { class: 'post' }, links),
          postC: el('line', { class: 'post' }, links),
          ab: el('line', { class: 'link' }, links),
          bc: el('line', { class: 'link' }, links),
          arc: el('path', { class: 'alpha-arc' }, links),
          pA: el('circle', { r: 1.5, class: 'pivot' }, links),
          pB: el('circle', { r: 1.9, class: 'pivot' }, links),
          pC: el('circle', { r: 1.5, class: 'pivot' }, links),
          tA: el('text', { class: 'pt-label' }, links),
          tB: el('text', { class: 'pt-label' }, links),
          tC: el('text', { class: 'pt-label' }, links),
          label: values.appendChild(document.createElement('div')),
        };
        j.tA.textContent = 'A';
        j.tB.textContent = 'B';
        j.tC.textContent = 'C';
        j.bone.dataset.joint = info.name;
        j.ab.dataset.joint = info.name;
        return j;
      });
      // The fingertip is drawn by the last bone's round cap.
      el('text', { x: 117, y: -60, class: 'f-sub', 'text-anchor': 'end' }, labels)
        .textContent = '1 unit = 1 mm · O₁ at each joint';
      hand.fingers.push({ finger: f.finger, box, joints });
    }
  }

  const set = (e, attrs) => { for (const k in attrs) e.setAttribute(k, attrs[k]); };
  const line = (e, p, q) => set(e, { x1: p[0].toFixed(2), y1: (-p[1]).toFixed(2), x2: q[0].toFixed(2), y2: (-q[1]).toFixed(2) });
  const dot = (e, p) => set(e, { cx: p[0].toFixed(2), cy: (-p[1]).toFixed(2) });

  function drawHand() {
    const stale = !state.wsOpen || (state.status && !state.status.connected) || performance.now() - state.lastSampleAt > 1500;
    const sample = state.latest;
    for (const f of hand.fingers) {
      f.box.classList.toggle('stale', !!stale);
      let O = [0, 0];
      let dir = 0; // direction of the proximal bone, world radians
      for (const j of f.joints) {
        const name = j.info.name;
        const v = sample && sample.joints[name];
        const ok = !!(v && v.ok);
        const good = state.lastGood[name];
        const theta = good ? good.theta : 0;
        const cd = Math.cos(dir), sd = Math.sin(dir);
        const W = (p) => [O[0] + p[0] * cd - p[1] * sd, O[1] + p[0] * sd + p[1] * cd];
        const pts = linkagePoints(j.info.h_mm, j.info.l1_mm, theta);
        const next = dir - theta;
        const L = phalanxMm(f.finger, j.kind);
        const end = [O[0] + L * Math.cos(next), O[1] + L * Math.sin(next)];
        line(j.bone, O, end);
        line(j.edge, O, end);
        dot(j.jc, O);
        j.jc.classList.toggle('bad', !ok && !!sample);
        const [h1, h2, h3, h4] = j.info.h_mm;
        const st = Math.sin(theta), ct = Math.cos(theta);
        const rot = (p) => [p[0] * ct + p[1] * st, -p[0] * st + p[1] * ct]; // R(-theta)
        if (pts) {
          const A = W(pts.A), B = W(pts.B), C = W(pts.C);
          line(j.vA, O, A);
          line(j.vC, O, C);
          line(j.postA, W([-h2, 0]), A);
          line(j.postC, W(rot([h4, 0])), C);
          line(j.ab, A, B);
          line(j.bc, B, C);
          dot(j.pA, A); dot(j.pB, B); dot(j.pC, C);
          set(j.tA, { x: (A[0] - 5.5).toFixed(1), y: (-A[1] + 1.5).toFixed(1) });
          set(j.tB, { x: (B[0] - 1.6).toFixed(1), y: (-B[1] - 3.2).toFixed(1) });
          set(j.tC, { x: (C[0] + 2.6).toFixed(1), y: (-C[1] + 1.5).toFixed(1) });
          j.arc.setAttribute('d', arcPath(B, A, C, 5));
          j.ab.classList.toggle('bad', !ok && !!sample);
          j.bc.classList.toggle('bad', !ok && !!sample);
        }
        const alphaShown = v ? v.alpha_rad : (pts ? pts.alpha : NaN);
        j.label.innerHTML = '<b>' + j.kind.toUpperCase() + '</b> θ ' + (good ? fmt(theta * DEG) + '°' : '–') + ' · α ' + fmt(alphaShown * DEG) + '°' + (sample && !ok ? ' · invalid' : '');
        j.label.classList.toggle('bad', !!sample && !ok);
        O = end;
        dir = next;
      }
    }
  }

  // The arc of radius r at B from direction BA to direction BC (screen coords).
  function arcPath(B, A, C, r) {
    const u = (P) => { const d = Math.hypot(P[0] - B[0], P[1] - B[1]) || 1; return [(P[0] - B[0]) / d, (P[1] - B[1]) / d]; };
    const a = u(A), c = u(C);
    const p = [B[0] + r * a[0], B[1] + r * a[1]];
    const q = [B[0] + r * c[0], B[1] + r * c[1]];
    // Sweep direction from the sign of the cross product, flipped for screen y.
    const cross = a[0] * c[1] - a[1] * c[0];
    const sweep = cross > 0 ? 0 : 1;
    return 'M' + p[0].toFixed(2) + ' ' + (-p[1]).toFixed(2) + ' A' + r + ' ' + r + ' 0 0 ' + sweep + ' ' + q[0].toFixed(2) + ' ' + (-q[1]).toFixed(2);
  }

  // ------------------------------------------------------------------ table

  function buildTable() {
    const tb = $('#angles tbody');
    tb.textContent = '';
    for (const f of state.fingers) {
      for (const j of f.joints) {
        const tr = document.createElement('tr');
        tr.dataset.joint = j.name;
        tr.innerHTML =
          '<td><input type="checkbox" aria-label="plot ' + esc(j.name) + '"' + (state.selected.has(j.name) ? ' checked' : '') + '></td>' +
          '<td><span class="swatch" style="background:' + state.colors[j.name] + '"></span>' + esc(j.name) + '</td>' +
          '<td class="num theta">–</td><td class="num alpha">–</td><td class="geom"></td>';
        tr.querySelector('input').addEventListener('change', (ev) => {
          if (ev.target.checked) state.selected.add(j.name); else state.selected.delete(j.name);
          dirty = true;
        });
        tb.appendChild(tr);
      }
    }
  }

  function updateGeometryTags() {
    if (!state.hello) return;
    for (const j of state.hello.joints) {
      const td = document.querySelector('#angles tr[data-joint="' + CSS.escape(j.name) + '"] .geom');
      if (!td) continue;
      td.innerHTML = j.calibrated
        ? '<span class="tag cal" title="calibrated; h = ' + j.h_mm.map((x) => x.toFixed(2)).join(', ') + ' mm">calibrated' + (Number.isFinite(j.e_max_deg) ? ' ' + fmt(j.e_max_deg, 2) + '°' : '') + '</span>'
        : '<span class="tag" title="h = ' + j.h_mm.map((x) => x.toFixed(1)).join(', ') + ' mm">nominal</span>';
    }
  }

  function updateTable() {
    const m = state.latest;
    if (!m) return;
    for (const tr of document.querySelectorAll('#angles tbody tr[data-joint]')) {
      const v = m.joints[tr.dataset.joint];
      if (!v) continue;
      tr.classList.toggle('bad', !v.ok);
      tr.querySelector('.theta').textContent = v.ok ? fmt(v.theta_rad * DEG) + ' °' : 'invalid';
      tr.querySelector('.alpha').textContent = fmt(v.alpha_rad * DEG) + ' °';
    }
  }

  function updateStatusLive() {
    const now = performance.now();
    while (state.rxTimes.length && state.rxTimes[0] < now - 1000) state.rxTimes.shift();
    $('#st-rx').textContent = state.rxTimes.length + ' samples/s (thinned to ≤ ' + WS_MAX_RATE_HZ + ')';
    $('#st-age').textContent = state.lastSampleAt ? ((now - state.lastSampleAt) / 1000).toFixed(1) + ' s ago' : 'none yet';
    if (!state.wsOpen) updateBanner();
  }

  // ------------------------------------------------------------------- plot

  function drawPlot() {
    const cv = $('#plot');
    const dpr = window.devicePixelRatio || 1;
    const w = cv.clientWidth, h = cv.clientHeight;
    if (!w || !h) return;
    if (cv.width !== Math.round(w * dpr) || cv.height !== Math.round(h * dpr)) {
      cv.width = Math.round(w * dpr);
      cv.height = Math.round(h * dpr);
    }
    const ctx = cv.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    const ml = 48, mr = 150, mt = 10, mb = 26;
    const pw = w - ml - mr, ph = h - mt - mb;
    const now = performance.now();
    const t0 = now - PLOT_WINDOW_MS;
    const sel = [...state.selected];
    let lo = -10, hi = 100;
    for (const n of sel) for (const [t, y] of state.history[n] || []) if (t >= t0 && Number.isFinite(y)) { lo = Math.min(lo, y); hi = Math.max(hi, y); }
    lo = Math.floor(lo / 30) * 30; hi = Math.ceil(hi / 30) * 30;
    if (lo > -10) lo = -10;
    const X = (t) => ml + ((t - t0) / PLOT_WINDOW_MS) * pw;
    const Y = (y) => mt + (1 - (y - lo) / (hi - lo)) * ph;
    ctx.font = '11px system-ui, sans-serif';
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#e6e9f0';
    ctx.fillStyle = '#6b7689';
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (let y = Math.ceil(lo / 30) * 30; y <= hi; y += 30) {
      ctx.beginPath(); ctx.moveTo(ml, Y(y)); ctx.lineTo(ml + pw, Y(y)); ctx.stroke();
      ctx.fillText(y + '°', ml - 6, Y(y));
    }
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (let s = 0; s <= 10; s += 2) {
      const x = X(now - s * 1000);
      ctx.beginPath(); ctx.moveTo(x, mt); ctx.lineTo(x, mt + ph); ctx.stroke();
      ctx.fillText(s === 0 ? 'now' : '−' + s + ' s', x, mt + ph + 6);
    }
    ctx.strokeStyle = '#c3cad6';
    ctx.strokeRect(ml, mt, pw, ph);
    ctx.save();
    ctx.beginPath(); ctx.rect(ml, mt, pw, ph); ctx.clip();
    ctx.lineWidth = 1.8;
    ctx.lineJoin = 'round';
    for (const n of sel) {
      const hist = state.history[n] || [];
      ctx.strokeStyle = state.colors[n] || '#333';
      ctx.beginPath();
      let pen = false;
      for (const [t, y] of hist) {
        if (t < t0 - 200) continue;
        if (!Number.isFinite(y)) { pen = false; continue; }
        if (pen) ctx.lineTo(X(t), Y(y)); else { ctx.moveTo(X(t), Y(y)); pen = true; }
      }
      ctx.stroke();
    }
    ctx.restore();
    // Legend with the current values.
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    ctx.font = '12px system-ui, sans-serif';
    sel.forEach((n, i) => {
      const y = mt + 10 + i * 20;
      ctx.fillStyle = state.colors[n] || '#333';
      ctx.fillRect(ml + pw + 14, y - 5, 12, 10);
      ctx.fillStyle = '#1b2433';
      const g = state.lastGood[n];
      ctx.fillText(n + '  ' + (g ? (g.theta * DEG).toFixed(1) + '°' : '–'), ml + pw + 32, y);
    });
    if (!sel.length) {
      ctx.fillStyle = '#6b7689';
      ctx.textAlign = 'center';
      ctx.fillText('No joint selected: tick “plot” in the joint table.', ml + pw / 2, mt + ph / 2);
    }
  }

  // ----------------------------------------------------------------- design

  // The design figures of one geometry: the same formulas as exoglove_core's
  // JointModel (alpha, theta_range, sensitivity_k, moment_arm_mm), so that
  // the page works on any hello without a round trip; the browser tests pin
  // them against `exoglove model --table --json`.
  //   r1 = |O1A| = hypot(h1, h2), r2 = |O1C| = hypot(h3, h4),
  //   phi = atan2(h1, h2) + atan2(h3, h4),
  //   AC^2 = r1^2 + r2^2 + 2 r1 r2 cos(theta - phi), alpha = 2 asin(AC / 2 l1),
  //   k = |r1 r2 sin(theta - phi) / (l1^2 sin alpha)|              (Eq 6),
  //   torque per newton = r1 r2 sin(beta1) / AC, beta1 = theta - phi + 180 deg (Eq 5).
  // The model's branch is theta in [phi - 180 deg, theta(alpha_max)]: at
  // phi - 180 deg A, O1 and C line up folded, at phi stretched out (alpha
  // stops growing, k = 0, beyond it alpha falls again and theta(alpha)
  // would be ambiguous), and where AC would exceed 2 l1 the links cannot
  // close. Returns {ok: false, reason} for a linkage that cannot be built.
  function designModel(h, l1) {
    const [h1, h2, h3, h4] = h;
    const r1 = Math.hypot(h1, h2), r2 = Math.hypot(h3, h4);
    const phi = Math.atan2(h1, h2) + Math.atan2(h3, h4);
    const base = { l1, r1, r2, phi };
    if (![l1, r1, r2, phi].every(Number.isFinite) || !(l1 > 0 && r1 > 0 && r2 > 0)) {
      return { ...base, ok: false, reason: 'invalid geometry (l₁, r₁ and r₂ must be positive lengths in mm)' };
    }
    const reach = 2 * l1, gap = Math.abs(r1 - r2);
    if (gap >= reach) {
      return { ...base, ok: false, reason: 'the linkage cannot be assembled: |r₁ − r₂| = ' + fmt(gap, 2) + ' mm ≥ 2 l₁ = ' + fmt(reach, 2) + ' mm' };
    }
    const c0 = (r1 * r1 + r2 * r2 - 2 * l1 * l1) / (2 * r1 * r2);
    const c1 = (2 * l1 * l1) / (2 * r1 * r2);
    const alphaMax = 2 * Math.asin(Math.min(r1 + r2, reach) / reach);
    const thetaMin = phi - Math.PI;
    const thetaMax = Math.acos(Math.max(-1, Math.min(1, c0 + c1 * Math.cos(alphaMax)))) + phi - Math.PI;
    return { ...base, ok: true, thetaMin, thetaMax, stretches: r1 + r2 <= reach };
  }

  // alpha (rad), k and the unit-force torque (N mm per N) at flexion theta
  // (rad); null out of reach.
  function designAt(m, theta) {
    if (!m.ok || !(theta >= m.thetaMin - 1e-12 && theta <= m.thetaMax + 1e-12)) return null;
    const { r1, r2, phi, l1 } = m;
    const ac = Math.sqrt(Math.max(0, r1 * r1 + r2 * r2 + 2 * r1 * r2 * Math.cos(theta - phi)));
    const alpha = 2 * Math.asin(Math.min(1, ac / (2 * l1)));
    const sa = Math.sin(alpha);
    const k = Math.abs(sa) < 1e-12 ? NaN : Math.abs((r1 * r2 * Math.sin(theta - phi)) / (l1 * l1 * sa));
    const torque = ac > 0 ? (r1 * r2 * Math.sin(theta - phi + Math.PI)) / ac : NaN;
    return { alpha, k, torque };
  }

  // The parts of 0..90 deg out of reach, [[from_deg, to_deg]], with why.
  function designGaps(m) {
    if (!m.ok) return [[0, 90, 'cannot be assembled']];
    const lo = m.thetaMin * DEG, hi = m.thetaMax * DEG;
    const out = [];
    if (lo > 0) out.push([0, Math.min(90, lo), 'folded: A, O₁ and C line up at θ = φ − 180° = ' + fmt(lo) + '°']);
    if (hi < 90) {
      out.push([Math.max(0, hi), 90, m.stretches
        ? 'stretched: at θ = φ = ' + fmt(hi) + '° α stops growing (k = 0); beyond it α falls again, so θ(α) would be ambiguous'
        : 'AC would be longer than 2 l₁ = ' + fmt(2 * m.l1, 1) + ' mm beyond θ = ' + fmt(hi) + '°: the links cannot close']);
    }
    return out;
  }

  const DESIGN_STEP_DEG = 0.5;
  const DESIGN_TABLE_DEG = [0, 15, 30, 45, 60, 75, 90];
  const design = {
    joint: null,            // joint analysed
    names: '',              // hello's joint names the select was built for
    geom: {},               // joint -> {h, l1} as of the last hello
    prev: {},               // joint -> {h, l1} before the last recalibration
    model: null,            // designModel of the joint analysed
    curve: [],              // [[theta_deg, {alpha, k, torque} | null]]
    prevCurve: null,
    redraws: 0,             // how often the curves were recomputed (for the tests)
    drawnKey: '',           // what the plots show now
  };

  function curveOf(m) {
    const out = [];
    for (let t = 0; t <= 90 + 1e-9; t += DESIGN_STEP_DEG) out.push([t, designAt(m, t / DEG)]);
    return out;
  }

  function designOnHello(h) {
    const names = h.joints.map((j) => j.name);
    for (const j of h.joints) {
      const old = design.geom[j.name];
      const now = { h: j.h_mm.slice(), l1: j.l1_mm };
      if (old && (old.l1 !== now.l1 || old.h.some((x, i) => x !== now.h[i]))) design.prev[j.name] = old;
      design.geom[j.name] = now;
    }
    const sel = $('#design-joint');
    if (names.join() !== design.names) {
      design.names = names.join();
      if (!names.includes(design.joint)) design.joint = names.includes('index.pip') ? 'index.pip' : names[0] || null;
      sel.innerHTML = names.map((n) => '<option' + (n === design.joint ? ' selected' : '') + '>' + esc(n) + '</option>').join('');
    }
    designCompute();
  }

  function designCompute() {
    const j = state.hello && state.hello.joints.find((x) => x.name === design.joint);
    if (!j) return;
    design.model = designModel(j.h_mm, j.l1_mm);
    design.curve = curveOf(design.model);
    const p = design.prev[j.name];
    design.prevCurve = p ? curveOf(designModel(p.h, p.l1)) : null;
    $('#design-prev-legend').hidden = !p;
    design.redraws += 1;
    const m = design.model;
    $('#design-geom').innerHTML =
      '<span class="tag' + (j.calibrated ? ' cal">calibrated' : '">nominal') + '</span> ' +
      'l₁ ' + fmt(j.l1_mm, 2) + ' mm · h₁…h₄ ' + j.h_mm.map((x) => fmt(x, 2)).join(', ') + ' mm · ' +
      'r₁ ' + fmt(m.r1, 2) + ' mm · r₂ ' + fmt(m.r2, 2) + ' mm · φ ' + fmt(m.phi * DEG, 2) + '°';
    const reach = $('#design-reach');
    const gaps = designGaps(m);
    const ks = design.curve.filter(([, v]) => v && Number.isFinite(v.k));
    const range = (key) => {
      const xs = ks.map(([, v]) => v[key]);
      return xs.length ? fmt(Math.min(...xs), key === 'k' ? 3 : 1) + '–' + fmt(Math.max(...xs), key === 'k' ? 3 : 1) : '–';
    };
    const figures = ks.length ? ' Over the reachable part of 0–90°: k ' + range('k') + ' °/°, torque ' + range('torque') + ' N·mm per N.' : '';
    if (!m.ok) {
      reach.className = 'design-reach bad';
      reach.textContent = 'This geometry ' + m.reason + '.';
    } else if (gaps.length) {
      reach.className = 'design-reach warn';
      reach.textContent = 'Out of reach: ' + gaps.map(([a, b, why]) => 'θ ' + fmt(a) + '°–' + fmt(b) + '° (' + why + ')').join('; ') +
        '. The model covers θ ' + fmt(m.thetaMin * DEG) + '° to ' + fmt(m.thetaMax * DEG) + '°.' + figures;
    } else {
      reach.className = 'design-reach ok';
      reach.textContent = 'Reaches the whole 0–90° range (the model covers θ ' + fmt(m.thetaMin * DEG) + '° to ' + fmt(m.thetaMax * DEG) + '°).' + figures;
    }
    reach.dataset.gaps = JSON.stringify(gaps.map(([a, b]) => [a, b]));
    $('#design-table tbody').innerHTML = DESIGN_TABLE_DEG.map((t) => {
      const v = designAt(m, t / DEG);
      return '<tr data-theta="' + t + '"' + (v ? '' : ' class="out"') + '><td>' + t + '°</td>' +
        (v ? '<td class="a">' + fmt(v.alpha * DEG, 2) + '°</td><td class="k">' + fmt(v.k, 3) + ' °/°</td><td class="t">' + fmt(v.torque, 2) + ' N·mm/N</td>'
          : '<td colspan="3">out of reach</td>') + '</tr>';
    }).join('');
    drawDesign(true);
  }

  // One design plot: value(v) over theta 0..90 deg.
  function drawDesignPlot(cv, key, unit, digits) {
    const dpr = window.devicePixelRatio || 1;
    const w = cv.clientWidth, h = cv.clientHeight;
    if (!w || !h) return;
    if (cv.width !== Math.round(w * dpr) || cv.height !== Math.round(h * dpr)) {
      cv.width = Math.round(w * dpr);
      cv.height = Math.round(h * dpr);
    }
    const ctx = cv.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    const ml = 52, mr = 14, mt = 22, mb = 34;
    const pw = w - ml - mr, ph = h - mt - mb;
    const vals = [];
    for (const c of [design.curve, design.prevCurve || []]) for (const [, v] of c) if (v && Number.isFinite(v[key])) vals.push(v[key]);
    let hi = vals.length ? 1.04 * Math.max(...vals) : 1;
    let lo = vals.length ? Math.min(0, ...vals) : 0;
    const step = niceStep((hi - lo) / 5);
    hi = Math.ceil(hi / step - 1e-9) * step;
    lo = Math.floor(lo / step + 1e-9) * step;
    if (hi <= lo) hi = lo + step;
    const X = (t) => ml + (t / 90) * pw;
    const Y = (y) => mt + (1 - (y - lo) / (hi - lo)) * ph;
    // Out of reach: hatched red.
    for (const [a, b] of designGaps(design.model)) {
      const x0 = X(a), x1 = X(b);
      ctx.save();
      ctx.fillStyle = 'rgba(214,69,69,.10)';
      ctx.fillRect(x0, mt, x1 - x0, ph);
      ctx.beginPath(); ctx.rect(x0, mt, x1 - x0, ph); ctx.clip();
      ctx.strokeStyle = 'rgba(214,69,69,.35)';
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (let x = x0 - ph; x < x1; x += 8) { ctx.moveTo(x, mt + ph); ctx.lineTo(x + ph, mt); }
      ctx.stroke();
      ctx.restore();
      if (x1 - x0 > 70) {
        ctx.fillStyle = '#a23232';
        ctx.font = '600 11px system-ui, sans-serif';
        ctx.textAlign = 'center';
        ctx.textBaseline = 'alphabetic';
        ctx.fillText('out of reach', (x0 + x1) / 2, mt + 16);
      }
    }
    ctx.font = '11px system-ui, sans-serif';
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#e6e9f0';
    ctx.fillStyle = '#6b7689';
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    const yd = step < 0.1 ? 2 : step < 1 ? 1 : 0;
    for (let y = lo; y <= hi + step / 2; y += step) {
      ctx.beginPath(); ctx.moveTo(ml, Y(y)); ctx.lineTo(ml + pw, Y(y)); ctx.stroke();
      ctx.fillText(y.toFixed(yd), ml - 6, Y(y));
    }
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (let t = 0; t <= 90; t += 15) {
      ctx.beginPath(); ctx.moveTo(X(t), mt); ctx.lineTo(X(t), mt + ph); ctx.stroke();
      ctx.fillText(t + '°', X(t), mt + ph + 5);
    }
    ctx.fillText('flexion θ (°)', ml + pw / 2, mt + ph + 19);
    ctx.save();
    ctx.translate(12, mt + ph / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    ctx.fillText(unit, 0, 0);
    ctx.restore();
    ctx.strokeStyle = '#c3cad6';
    ctx.strokeRect(ml, mt, pw, ph);
    const trace = (curve, color, dash, width) => {
      ctx.save();
      ctx.beginPath(); ctx.rect(ml, mt, pw, ph); ctx.clip();
      ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash); ctx.lineJoin = 'round';
      ctx.beginPath();
      let pen = false;
      for (const [t, v] of curve) {
        if (!v || !Number.isFinite(v[key])) { pen = false; continue; }
        if (pen) ctx.lineTo(X(t), Y(v[key])); else { ctx.moveTo(X(t), Y(v[key])); pen = true; }
      }
      ctx.stroke();
      ctx.restore();
    };
    if (design.prevCurve) trace(design.prevCurve, '#8d99ae', [5, 4], 1.6);
    trace(design.curve, '#2a6fdb', [], 2.2);
    // The live flexion of this joint.
    const g = state.lastGood[design.joint];
    const now = state.latest && state.latest.joints[design.joint];
    ctx.textBaseline = 'middle';
    ctx.font = '600 11.5px system-ui, sans-serif';
    if (now && !now.ok) {
      ctx.fillStyle = '#a23232';
      ctx.textAlign = 'left';
      ctx.fillText('live θ: invalid reading' + (g ? ' (last valid ' + fmt(g.theta * DEG) + '°)' : ''), ml + 4, 10);
    } else if (g) {
      const t = g.theta * DEG;
      const v = designAt(design.model, g.theta);
      if (t >= 0 && t <= 90) {
        ctx.strokeStyle = '#e8590c'; ctx.lineWidth = 1.2;
        ctx.beginPath(); ctx.moveTo(X(t), mt); ctx.lineTo(X(t), mt + ph); ctx.stroke();
        if (v && Number.isFinite(v[key])) {
          ctx.fillStyle = '#e8590c';
          ctx.beginPath(); ctx.arc(X(t), Y(v[key]), 4, 0, 2 * Math.PI); ctx.fill();
        }
      }
      ctx.fillStyle = '#b8470a';
      ctx.textAlign = 'left';
      ctx.fillText('live θ ' + fmt(t) + '°: ' + (v && Number.isFinite(v[key]) ? fmt(v[key], digits) + ' ' + unit.replace(/^.*\((.*)\)$/, '$1') : 'out of reach'), ml + 4, 10);
    }
  }

  function niceStep(x) {
    if (!(x > 0)) return 1;
    const p = Math.pow(10, Math.floor(Math.log10(x)));
    const f = x / p;
    return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 2.5 ? 2.5 : f <= 5 ? 5 : 10) * p;
  }

  function drawDesign(force = false) {
    if (!design.model) return;
    // Redraw only when something on the plots changed (the live marker moves in 0.1 deg steps).
    const g = state.lastGood[design.joint];
    const now = state.latest && state.latest.joints[design.joint];
    const key = [design.redraws, g ? (g.theta * DEG).toFixed(1) : '', now && !now.ok, $('#design-k').clientWidth].join('|');
    if (!force && key === design.drawnKey) return;
    design.drawnKey = key;
    drawDesignPlot($('#design-k'), 'k', 'k (°/°)', 3);
    drawDesignPlot($('#design-torque'), 'torque', 'torque (N·mm/N)', 1);
  }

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
    $('#force-contacts').innerHTML = f.contacts.length
      ? 'in contact: ' + f.contacts.map((c) => '<span class="chip">' + esc(c) + '</span>').join(' ')
      : '<span class="muted">no contact</span>';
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
    const r = await fetch(url, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
    let data = null;
    try { data = await r.json(); } catch (e) { /* not JSON */ }
    if (!r.ok) throw new Error((data && data.error) || ('HTTP ' + r.status));
    return data;
  }

  // ------------------------------------------------------------------- loop

  let dirty = true;
  function frame() {
    if (dirty && state.hello) { drawHand(); dirty = false; }
    drawPlot();
    requestAnimationFrame(frame);
  }
  setInterval(() => { updateTable(); updateStatusLive(); updateMeter(); drawDesign(); renderForce(); dirty = true; }, 100);
  $('#design-joint').addEventListener('change', (ev) => { design.joint = ev.target.value; designCompute(); });

  // For tests and the console.
  window.exoglove = { state, wiz, design, force, linkagePoints, dipFromPip, designModel, designAt, designGaps };

  renderWizard();
  connect();
  requestAnimationFrame(frame);
})();
