// exoglove dashboard: The render loop and start-up; runs last.
// A classic script sharing the page's global scope with app.js (see there).
'use strict';

// ------------------------------------------------------------------- loop

let dirty = true;
function frame() {
  if (dirty && state.hello) { drawHand(); dirty = false; }
  drawPlot();
  requestAnimationFrame(frame);
}
setInterval(() => { updateTable(); updateStatusLive(); updateMeter(); drawDesign(); renderForce(); renderHands(); dirty = true; }, 100);
$('#design-joint').addEventListener('change', (ev) => { design.joint = ev.target.value; designCompute(); });

// For tests and the console.
window.exoglove = { state, wiz, design, force, linkagePoints, dipFromPip, designModel, designAt, designGaps };

renderWizard();
connect();
requestAnimationFrame(frame);
