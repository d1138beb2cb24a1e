// exoglove dashboard: the OpenXR hand skeleton (`exoglove run --skeleton openxr`),
// both hands in two orthographic views of hand space: from above (x across,
// z down the page: the fingers point up) and from the side (z across, y up).
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

const SKELETON_FINGERS = ['thumb', 'index', 'middle', 'ring', 'little'];
const SKELETON_COLOURS = { right: '#d9822b', left: '#2b7bd9' };
// What the views show of hand space, metres: [min, max] per axis.
const SKELETON_BOX = { x: [-0.13, 0.13], y: [-0.15, 0.06], z: [-0.22, 0.04] };

const skel = {
  hands: {},       // handedness -> { joints: {name: pose}, at: performance.now() }
  lastDraw: null,  // { views, chains, joints } of the last drawing (for tests)
  dirty: false,
};

/** Keeps the newest skeleton of each hand (called for every sample). */
function skeletonOnSample(m) {
  const sk = m && m.skeleton;
  if (!sk || sk.space !== 'openxr' || !Array.isArray(sk.joints)) return;
  const joints = {};
  for (const j of sk.joints) joints[j.name] = j;
  skel.hands[sk.handedness] = { joints, at: performance.now() };
  skel.dirty = true;
}

/** A hand-space point in view `v` ('top' or 'side') of a w x h panel, pixels. */
function skeletonProject(v, p, w, h) {
  const [ax, ay, flipY] = v === 'top' ? ['x', 'z', false] : ['z', 'y', true];
  const i = { x: 0, y: 1, z: 2 };
  const bx = SKELETON_BOX[ax], by = SKELETON_BOX[ay];
  const s = Math.min(w / (bx[1] - bx[0]), h / (by[1] - by[0]));
  const u = (p[i[ax]] - bx[0]) * s;
  const t = (p[i[ay]] - by[0]) * s;
  return [u, flipY ? h - t : t];
}

function drawSkeleton() {
  const card = document.querySelector('#skeleton-card');
  const canvas = document.querySelector('#skeleton');
  if (!canvas || !card) return;
  const hands = Object.keys(skel.hands).sort();
  card.hidden = hands.length === 0;
  if (!skel.dirty) return;
  skel.dirty = false;
  const dpr = window.devicePixelRatio || 1;
  const W = canvas.clientWidth || 600, H = canvas.clientHeight || 280;
  canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, W, H);
  const pw = W / 2, stats = { views: 0, chains: 0, joints: 0 };
  for (const [k, v] of [[0, 'top'], [1, 'side']]) {
    ctx.save();
    ctx.translate(k * pw, 0);
    ctx.strokeStyle = '#ccc'; ctx.strokeRect(0.5, 0.5, pw - 1, H - 1);
    ctx.fillStyle = '#888'; ctx.font = '11px sans-serif';
    ctx.fillText(v === 'top' ? 'from above (x, z)' : 'from the side (z, y)', 6, 14);
    stats.views++;
    for (const hand of hands) {
      const J = skel.hands[hand].joints;
      ctx.strokeStyle = SKELETON_COLOURS[hand] || '#555';
      ctx.fillStyle = ctx.strokeStyle;
      ctx.lineWidth = 2;
      for (const f of SKELETON_FINGERS) {
        const names = ['wrist', `${f}_metacarpal`, `${f}_proximal`, `${f}_intermediate`, `${f}_distal`, `${f}_tip`]
          .filter((n) => J[n]);
        ctx.beginPath();
        names.forEach((n, i) => {
          const [x, y] = skeletonProject(v, J[n].position_m, pw, H);
          if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
        });
        ctx.stroke();
        stats.chains++;
        for (const n of names) {
          const [x, y] = skeletonProject(v, J[n].position_m, pw, H);
          ctx.beginPath();
          ctx.arc(x, y, 2.5, 0, 2 * Math.PI);
          if (J[n].measured) ctx.fill(); else ctx.stroke();
          stats.joints++;
        }
      }
    }
    ctx.restore();
  }
  skel.lastDraw = stats;
}

function skeletonFrame() {
  drawSkeleton();
  requestAnimationFrame(skeletonFrame);
}
requestAnimationFrame(skeletonFrame);

// For tests and the console.
window.exogloveSkeleton = { skel, skeletonOnSample, skeletonProject };
