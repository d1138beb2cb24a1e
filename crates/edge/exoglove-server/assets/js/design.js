// exoglove dashboard: The design analysis of hello's geometry: k and the unit-force torque over theta.
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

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
  geom: {},               // designKey(joint) -> {h, l1} as of the last hello
  prev: {},               // designKey(joint) -> {h, l1} before the last recalibration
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

/** The key of a joint's geometry: in a two-glove run, the hand shown and
 * the joint (each hand's hello names its joints plainly), so that picking
 * the other hand is not taken for a recalibration. */
function designKey(name) {
  return (typeof hands !== 'undefined' && hands.selected ? hands.selected + ':' : '') + name;
}

function designOnHello(h) {
  const names = h.joints.map((j) => j.name);
  for (const j of h.joints) {
    const key = designKey(j.name);
    const old = design.geom[key];
    const now = { h: j.h_mm.slice(), l1: j.l1_mm };
    if (old && (old.l1 !== now.l1 || old.h.some((x, i) => x !== now.h[i]))) design.prev[key] = old;
    design.geom[key] = now;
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
  const p = design.prev[designKey(j.name)];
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
