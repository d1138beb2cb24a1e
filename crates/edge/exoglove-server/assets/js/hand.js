// exoglove dashboard: The live hand and its linkages (one SVG per finger), the joint-angle table and the rolling plot.
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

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
