// exoglove dashboard: two gloves in one run (`exoglove run --hands`, `demo --hands 2`).
// Every message of such a run carries its `hand` ("left" or "right") and
// names its joints with the hand first (`left.index.pip`), in a sample's
// `force.joints` too. The "Both hands"
// card shows each hand's joints and force state side by side; the skeleton
// view draws both; the other views (the side view, the table, the plot, the
// wizard, the force card, the design analysis) show the hand picked on the
// card, fed with its messages under their plain names (`index.pip`), and
// every request the page sends names that hand (`?hand=left`).
// A one-glove run's messages carry no `hand`: none of this shows.
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

const hands = {
  names: [],            // hands seen, in order of their first message
  selected: null,       // the hand the single-hand views show
  by: {},               // hand -> { hello, status, latest, samples, built }
};

function handData(h) {
  if (!hands.by[h]) {
    hands.by[h] = { hello: null, status: null, latest: null, samples: 0, built: '' };
    hands.names.push(h);
    hands.names.sort();
    if (!hands.selected) hands.selected = hands.names.includes('right') ? 'right' : h;
    buildHandsPick();
  }
  return hands.by[h];
}

/** `name` without the hand's prefix (`left.index.pip` -> `index.pip`). */
function unprefixed(h, name) {
  return name.startsWith(h + '.') ? name.slice(h.length + 1) : name;
}

/** A message of hand `h` as the single-hand views read it. */
function plainMessage(h, msg) {
  const m = Object.assign({}, msg);
  delete m.hand;
  if (msg.type === 'sample') {
    m.joints = {};
    for (const [k, v] of Object.entries(msg.joints || {})) m.joints[unprefixed(h, k)] = v;
    if (msg.force) m.force = Object.assign({}, msg.force, { joints: (msg.force.joints || []).map((n) => unprefixed(h, n)) });
  } else if (msg.type === 'hello') {
    m.joints = (msg.joints || []).map((j) => Object.assign({}, j, { name: unprefixed(h, j.name) }));
  }
  return m;
}

/** Every message of a two-glove run: kept per hand, and the picked hand's handed on. */
function handsOnMessage(msg) {
  const h = String(msg.hand);
  const d = handData(h);
  if (msg.type === 'sample') {
    d.latest = msg;
    d.samples += 1;
    // The skeleton view draws every hand (its messages name their handedness).
    if (h !== hands.selected) skeletonOnSample(msg);
  } else if (msg.type === 'hello') {
    d.hello = msg;
  } else if (msg.type === 'status') {
    d.status = msg;
  }
  if (h !== hands.selected) return;
  const m = plainMessage(h, msg);
  if (m.type === 'sample') onSample(m);
  else if (m.type === 'status') onStatus(m);
  else if (m.type === 'hello') onHello(m);
}

/** `url` naming the picked hand, in a two-glove run. */
function withHand(url) {
  return hands.selected ? url + (url.includes('?') ? '&' : '?') + 'hand=' + encodeURIComponent(hands.selected) : url;
}

function buildHandsPick() {
  const card = $('#hands-card');
  card.hidden = false;
  const root = $('#hands-pick');
  root.innerHTML = 'The views below show the ' + hands.names.map((h) =>
    '<button type="button" class="hand-pick" data-hand="' + esc(h) + '" aria-pressed="' + (h === hands.selected) + '">' + esc(h) + ' hand</button>').join(' ');
  for (const b of root.querySelectorAll('button')) b.addEventListener('click', () => pickHand(b.dataset.hand));
  // Every single-hand card names the hand it shows (and the wizard and the
  // force controls act on).
  for (const id of SINGLE_HAND_CARDS) {
    const h2 = document.querySelector('#' + id + ' h2');
    if (!h2) continue;
    let badge = h2.querySelector('.hand-badge');
    if (!badge) {
      badge = document.createElement('span');
      badge.className = 'hand-badge';
      h2.insertBefore(badge, h2.firstChild);
    }
    badge.textContent = hands.selected + ' hand';
  }
}

const SINGLE_HAND_CARDS = ['hand-card', 'angles-card', 'plot-card', 'status-card', 'wizard-card', 'force-card', 'design-card'];

/** Shows hand `h` in the single-hand views (not while the wizard runs on the other). */
function pickHand(h) {
  if (h === hands.selected || !hands.by[h]) return;
  if (wiz.step !== 'setup') {
    wiz.note = 'Finish or cancel the calibration of the ' + hands.selected + ' hand before picking the ' + h + ' hand.';
    renderWizard();
    return;
  }
  hands.selected = h;
  Object.assign(state, { hello: null, status: null, latest: null, lastGood: {}, history: {}, selected: new Set(), fingers: [], clockOffset: null });
  const d = hands.by[h];
  if (d.hello) onHello(plainMessage(h, d.hello));
  if (d.status) onStatus(plainMessage(h, d.status));
  if (d.latest) onSample(plainMessage(h, d.latest));
  buildHandsPick();
  dirty = true;
}

function buildHandColumn(h, d) {
  const names = d.hello ? d.hello.joints.map((j) => j.name) : Object.keys((d.latest && d.latest.joints) || {});
  const key = names.join();
  if (d.built === key && document.querySelector('#hands .hand-col[data-hand="' + CSS.escape(h) + '"]')) return;
  d.built = key;
  let col = document.querySelector('#hands .hand-col[data-hand="' + CSS.escape(h) + '"]');
  if (!col) {
    col = document.createElement('div');
    col.className = 'hand-col';
    col.dataset.hand = h;
    $('#hands').appendChild(col);
    [...$('#hands').children].sort((a, b) => a.dataset.hand.localeCompare(b.dataset.hand)).forEach((c) => $('#hands').appendChild(c));
  }
  col.innerHTML = '<h3>' + esc(h) + ' hand <span class="hand-link pill pill-wait">waiting</span></h3>' +
    '<table class="angles hand-angles"><thead><tr><th>joint</th><th class="num">θ</th><th class="num">α</th><th>force</th></tr></thead><tbody>' +
    names.map((n) => '<tr data-joint="' + esc(n) + '"><td>' + esc(n) + '</td><td class="num theta">–</td><td class="num alpha">–</td><td class="hand-force">–</td></tr>').join('') +
    '</tbody></table><p class="hand-force-mode muted">force feedback: –</p>';
}

/** Redraws the "Both hands" card from each hand's latest messages (every 100 ms). */
function renderHands() {
  for (const h of hands.names) {
    const d = hands.by[h];
    buildHandColumn(h, d);
    const col = document.querySelector('#hands .hand-col[data-hand="' + CSS.escape(h) + '"]');
    const link = col.querySelector('.hand-link');
    if (d.status) {
      link.className = 'hand-link pill pill-' + (d.status.connected ? 'ok' : 'bad');
      link.textContent = (d.status.connected ? 'connected' : 'disconnected') + ' · ' + fmt(d.status.rate_hz, 0) + ' Hz';
    }
    const m = d.latest;
    if (!m) continue;
    const f = m.force;
    const forceAt = {};
    // The force state names its joints with the hand first, as the samples do.
    if (f) f.joints.forEach((n, i) => { forceAt[h + '.' + unprefixed(h, n)] = i; });
    for (const tr of col.querySelectorAll('tbody tr[data-joint]')) {
      const v = m.joints[tr.dataset.joint];
      if (!v) continue;
      tr.classList.toggle('bad', !v.ok);
      tr.querySelector('.theta').textContent = v.ok ? fmt(v.theta_rad * DEG) + ' °' : 'invalid';
      tr.querySelector('.alpha').textContent = fmt(v.alpha_rad * DEG) + ' °';
      const i = forceAt[tr.dataset.joint];
      tr.querySelector('.hand-force').textContent = i === undefined ? '–'
        : 'set ' + forceN(f.setpoint_n[i]) + ' · meas ' + forceN(f.measured_n[i]) + (f.braked[i] ? ' · braked' : '');
    }
    const mode = col.querySelector('.hand-force-mode');
    mode.dataset.mode = f ? f.mode : 'off';
    mode.textContent = f
      ? 'force feedback: ' + f.mode + (f.contacts.length ? ' · in contact: ' + f.contacts.join(', ') : '') + (f.holder ? ' · held by ' + f.holder : '')
      : 'force feedback: off';
  }
}

// For tests and the console.
window.exogloveHands = { hands, pickHand, withHand };
