// The key of the 3D view: what the surface colours, curve colours and the curvature ramp mean.
import { CURVE_COLOURS } from './curves_overlay.js';
import { QUAD_PATCH, TRIANGLE_PATCH } from './viewer.js';

/**
 * @param {HTMLElement} element
 * @param {{result: boolean, curvature: {low, high}|null, curves: {curves, prescribed, surface}|null}} legend
 */
export function renderLegend(element, { result, curvature, curves }) {
  const rows = [];
  if (curvature) {
    rows.push(text('mean curvature H'), ramp(), rampLabels(curvature.low, curvature.high));
  } else {
    rows.push(swatch(`#${TRIANGLE_PATCH.getHexString()}`, result ? 'triangle patches' : 'triangles'),
      swatch(`#${QUAD_PATCH.getHexString()}`, result ? 'quad patches' : 'quads'));
  }
  if (curves && curves.curves) {
    rows.push(swatch(CURVE_COLOURS.curve, `curves (${curves.curves})`));
    if (curves.prescribed) rows.push(swatch(CURVE_COLOURS.prescribed, 'prescribed co-normals'));
    if (curves.surface) rows.push(swatch(CURVE_COLOURS.surface, "the surface's co-normals"));
  }
  element.replaceChildren(...rows);
}

function text(t) {
  const d = document.createElement('div');
  d.textContent = t;
  return d;
}

function swatch(colour, label) {
  const d = document.createElement('div');
  const s = document.createElement('span');
  s.className = 'swatch';
  s.style.background = colour;
  d.append(s, label);
  return d;
}

function ramp() {
  const d = document.createElement('div');
  d.className = 'ramp';
  return d;
}

function rampLabels(low, high) {
  const d = document.createElement('div');
  d.className = 'ramp-labels';
  for (const v of [low, 0, high]) {
    const s = document.createElement('span');
    s.textContent = v === 0 ? '0' : v.toPrecision(3);
    d.append(s);
  }
  return d;
}
