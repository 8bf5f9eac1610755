// Mean-curvature colouring: a diverging blue-white-red ramp (Moreland's cool-warm), symmetric
// about H = 0 so the sign reads at a glance, clipped at the 98th percentile of |H| so the strip
// along a bending boundary, where |H| peaks (README "Known limits"), does not wash out the rest.
import * as THREE from 'three';

const COOL = new THREE.Color().setRGB(0.23, 0.299, 0.754, THREE.SRGBColorSpace);
const WHITE = new THREE.Color().setRGB(0.97, 0.97, 0.97, THREE.SRGBColorSpace);
const WARM = new THREE.Color().setRGB(0.706, 0.016, 0.15, THREE.SRGBColorSpace);

/**
 * @param {THREE.BufferAttribute[]} attributes the `_mean_curvature` attributes of the primitives
 * @returns {{limit: number, colours: Map<THREE.BufferAttribute, THREE.BufferAttribute>}|null}
 */
export function curvatureColours(attributes) {
  const magnitudes = [];
  for (const a of attributes) for (let i = 0; i < a.count; ++i) if (Number.isFinite(a.getX(i))) magnitudes.push(Math.abs(a.getX(i)));
  if (!magnitudes.length) return null;
  magnitudes.sort((x, y) => x - y);
  const limit = Math.max(magnitudes[Math.floor(0.98 * (magnitudes.length - 1))], 1e-9);
  const colours = new Map();
  const c = new THREE.Color();
  for (const a of attributes) {
    const rgb = new Float32Array(a.count * 3);
    for (let i = 0; i < a.count; ++i) {
      const t = Math.max(-1, Math.min(1, (a.getX(i) || 0) / limit));
      c.copy(WHITE).lerp(t < 0 ? COOL : WARM, Math.abs(t));
      rgb.set([c.r, c.g, c.b], 3 * i);
    }
    colours.set(a, new THREE.BufferAttribute(rgb, 3));
  }
  return { limit, colours };
}
