// exoglove dashboard: plain JavaScript, no build step, no dependencies.
//
// Data: one WebSocket at /ws (hello, then status and sample messages, JSON;
// angles in radians on the wire, shown here in degrees). The wizard's POSTs
// go to /api/*, each with the run's token in X-Exoglove-Token (the server
// puts it in the page's <meta name="exoglove-token">; a page of another
// site cannot read it). Everything here must work offline.
//
// Views: the live hand and its linkages, the joint-angle table, a rolling
// plot, the device status, the calibration wizard, the force-feedback state
// of each sample (`force`), and the design analysis (k and the unit-force
// torque over theta) of hello's geometry.
//
// The page is split into classic scripts that share one global scope, loaded
// in this order by index.html: app.js (constants, helpers, geometry, state),
// js/connection.js, js/hand.js, js/design.js, js/force.js, js/wizard.js and
// js/main.js, which starts everything once all are loaded. No build step.
'use strict';

const DEG = 180 / Math.PI;
const SVGNS = 'http://www.w3.org/2000/svg';
const KIND_ORDER = { mp: 0, pip: 1, dip: 2 };
const DEFAULT_PHALANX_MM = { mp: 44, pip: 26, dip: 18 };
const BONE_WIDTH_MM = { mp: 15, pip: 13, dip: 11 };
const PALETTE = ['#2a6fdb', '#e8590c', '#1f9d55', '#9c36b5', '#d6336c', '#0c8599', '#5c7cfa', '#b08900'];
const PLOT_WINDOW_MS = 10000;
const WS_MAX_RATE_HZ = 120;
// The run's secret, required on every state-changing request. A restarted
// server has a new one: the page reads it again on every reconnection.
const TOKEN_HEADER = 'X-Exoglove-Token';
let TOKEN = (document.querySelector('meta[name="exoglove-token"]') || {}).content || '';

async function refreshToken() {
  try {
    const r = await fetch('/', { cache: 'no-store' });
    const doc = new DOMParser().parseFromString(await r.text(), 'text/html');
    const meta = doc.querySelector('meta[name="exoglove-token"]');
    if (meta && meta.content) TOKEN = meta.content;
  } catch (e) { /* the next reconnection tries again */ }
}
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
