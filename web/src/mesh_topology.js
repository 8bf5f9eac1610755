// Small topology and geometry helpers over a control mesh {vertices: [[x,y,z]], faces: [[i,j,k(,l)]]}:
// its boundary loops (which the server treats as boundary curves whether listed or not), vertex
// normals, co-normals along a curve, and the limit curve of a sharp curve for drawing.

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);
const unit = (a) => { const n = norm(a); return n > 0 ? scale(a, 1 / n) : [0, 0, 0]; };

/**
 * The mesh's boundary loops, each a closed list of vertex indices in the direction of its
 * faces' edges, so the surface lies to the left of the loop (the side `conormals` describe).
 */
export function boundaryLoops(faces) {
  const directed = new Set();
  for (const f of faces) f.forEach((a, k) => directed.add(`${a},${f[(k + 1) % f.length]}`));
  const next = new Map();  // boundary edge a -> b: the reverse edge b -> a belongs to no face
  for (const f of faces) {
    f.forEach((a, k) => {
      const b = f[(k + 1) % f.length];
      if (!directed.has(`${b},${a}`)) next.set(a, b);
    });
  }
  const loops = [];
  const seen = new Set();
  for (const start of next.keys()) {
    if (seen.has(start)) continue;
    const loop = [];
    for (let v = start; v !== undefined && !seen.has(v); v = next.get(v)) {
      seen.add(v);
      loop.push(v);
    }
    if (loop.length >= 3) loops.push(loop);
  }
  return loops;
}

/**
 * The vertices the subdivision rules treat as corners (engine/mesh/topology.cpp): listed ones,
 * those where three or more sharp edges (boundary edges and curve edges) meet, and boundary
 * vertices of a single face.
 */
export function cornerVertices({ faces }, curves = [], corners = []) {
  const edgeKey = (a, b) => (a < b ? `${a},${b}` : `${b},${a}`);
  const faceCount = new Map(), edgeFaces = new Map();
  for (const f of faces) {
    f.forEach((a, k) => {
      faceCount.set(a, (faceCount.get(a) ?? 0) + 1);
      const key = edgeKey(a, f[(k + 1) % f.length]);
      edgeFaces.set(key, (edgeFaces.get(key) ?? 0) + 1);
    });
  }
  const sharp = new Set([...edgeFaces].filter(([, n]) => n === 1).map(([key]) => key));
  const boundary = new Set([...sharp].flatMap((key) => key.split(',').map(Number)));
  for (const c of curves) {
    const v = c.vertices;
    for (let i = 0; i + 1 < v.length; ++i) sharp.add(edgeKey(v[i], v[i + 1]));
    if (c.closed && v.length > 2) sharp.add(edgeKey(v[v.length - 1], v[0]));
  }
  const count = new Map();
  for (const key of sharp) for (const v of key.split(',').map(Number)) count.set(v, (count.get(v) ?? 0) + 1);
  const out = new Set(corners);
  for (const [v, n] of count) if (n >= 3) out.add(v);
  for (const v of boundary) if (faceCount.get(v) === 1) out.add(v);
  return out;
}

/** Unit vertex normals, area-weighted over the faces at each vertex (as the server's control tessellation). */
export function vertexNormals({ vertices, faces }) {
  const normals = vertices.map(() => [0, 0, 0]);
  for (const f of faces) {
    f.forEach((v, k) => {
      const p = vertices[v];
      const a = vertices[f[(k + 1) % f.length]], b = vertices[f[(k + f.length - 1) % f.length]];
      normals[v] = add(normals[v], cross(sub(a, p), sub(b, p)));
    });
  }
  return normals.map(unit);
}

/**
 * Outward unit co-normals along a curve whose surface lies to its left, read off the mesh's
 * tangent planes (t × n) and turned `tiltDegrees` away from the normal side: tilt 0 keeps
 * the surface's current tangent plane (G1 with the mesh as it is), 30 bends the boundary down
 * as in examples/spherical-cap.json. Corners (cornerVertices) get zero: no control there.
 */
export function tiltedConormals(mesh, curve, closed, tiltDegrees, normals = vertexNormals(mesh), corners = new Set()) {
  const p = (i) => mesh.vertices[curve[i]];
  const last = curve.length - 1;
  const tilt = (tiltDegrees * Math.PI) / 180;
  return curve.map((v, i) => {
    // At a corner the co-normals of the two curves meeting there must lie in their plane
    // (engine/flow/pieces.h), which a tilted one is not: the corner gets no control (zero).
    if (corners.has(v)) return [0, 0, 0];
    const prev = closed ? p((i + last) % curve.length) : p(Math.max(i - 1, 0));
    const next = closed ? p((i + 1) % curve.length) : p(Math.min(i + 1, last));
    const outward = unit(cross(sub(next, prev), normals[v]));
    return add(scale(outward, Math.cos(tilt)), scale(normals[v], -Math.sin(tilt))).map((c) => Number(c.toFixed(12)));
  });
}

/**
 * Points of the limit curve of a sharp curve, which the hybrid scheme's crease rule makes the
 * uniform cubic B-spline of the curve's control points (ENGINE.md §2); open curves end at their
 * end points (corner ends, phantom points 2 p0 - p1). `samples` points per span.
 */
export function limitCurve(points, closed, samples = 8) {
  const n = points.length;
  if (n < 2) return points.slice();
  const at = closed
    ? (i) => points[((i % n) + n) % n]
    : (i) => (i < 0 ? sub(scale(points[0], 2), points[1]) : i >= n ? sub(scale(points[n - 1], 2), points[n - 2]) : points[i]);
  const spans = closed ? n : n - 1;
  const out = [];
  for (let s = 0; s < spans; ++s) {
    for (let k = 0; k < samples; ++k) out.push(bspline(at(s - 1), at(s), at(s + 1), at(s + 2), k / samples));
  }
  out.push(closed ? out[0] : points[n - 1]);
  return out;
}

/**
 * A curve cut at its corners into chains that each end at corners (both ends included), since
 * the limit curve interpolates corners; a closed curve without corners stays one closed chain.
 */
export function splitAtCorners(vertices, closed, corners) {
  const cuts = vertices.map((v, i) => (corners.has(v) ? i : -1)).filter((i) => i >= 0);
  if (!cuts.length) return [{ vertices, closed }];
  const chains = [];
  if (!closed) {
    const ends = [...new Set([0, ...cuts, vertices.length - 1])].sort((a, b) => a - b);
    for (let k = 0; k + 1 < ends.length; ++k) chains.push({ vertices: vertices.slice(ends[k], ends[k + 1] + 1), closed: false });
    return chains;
  }
  const n = vertices.length;
  for (let k = 0; k < cuts.length; ++k) {
    const from = cuts[k], to = k + 1 < cuts.length ? cuts[k + 1] : cuts[0] + n;
    const chain = [];
    for (let i = from; i <= to; ++i) chain.push(vertices[i % n]);
    chains.push({ vertices: chain, closed: false });
  }
  return chains;
}

/** Where the limit curve passes a control point: (p_{i-1} + 4 p_i + p_{i+1}) / 6, end points themselves. */
export function limitCurveVertices(points, closed) {
  const n = points.length;
  return points.map((p, i) => {
    if (!closed && (i === 0 || i === n - 1)) return p;
    const a = points[(i + n - 1) % n], b = points[(i + 1) % n];
    return scale(add(add(a, b), scale(p, 4)), 1 / 6);
  });
}

function bspline(p0, p1, p2, p3, t) {
  const s = 1 - t;
  const w = [s * s * s / 6, (3 * t * t * t - 6 * t * t + 4) / 6, (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6, t * t * t / 6];
  return [0, 1, 2].map((c) => w[0] * p0[c] + w[1] * p1[c] + w[2] * p2[c] + w[3] * p3[c]);
}

/** Whether two vertex lists are the same closed loop (any start; either direction). */
export function sameLoop(a, b) {
  if (a.length !== b.length) return false;
  const set = new Set(a);
  return b.every((v) => set.has(v));
}
