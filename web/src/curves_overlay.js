// The design's sharp curves drawn over the surface with their co-normals as short segments
// (seed Fig. 1(a)): each curve as its limit curve (the cubic B-spline of its control points),
// prescribed co-normals (the job's `conormals`, G1 data for the Willmore flow) in magenta and,
// on boundary curves without them, the surface's own co-normals (t × n of the control mesh) in
// teal, so one sees what the flow is asked to keep and what it is free to change.
import * as THREE from 'three';
import { LineSegments2 } from 'three/examples/jsm/lines/LineSegments2.js';
import { LineSegmentsGeometry } from 'three/examples/jsm/lines/LineSegmentsGeometry.js';
import { LineMaterial } from 'three/examples/jsm/lines/LineMaterial.js';
import { boundaryLoops, cornerVertices, limitCurve, limitCurveVertices, sameLoop, splitAtCorners, tiltedConormals, vertexNormals } from './mesh_topology.js';

export const CURVE_COLOURS = { curve: '#1b2a4a', prescribed: '#d0308f', surface: '#13a39a' };

/**
 * @param {{vertices: number[][], faces: number[][]}} mesh control mesh whose indices the curves use
 * @param {object[]} curves the job's curves (boundary loops not among them are added)
 * @param {number[]} corners the job's listed corners
 * @param {number} size the model's bounding-box diagonal (co-normal segments are 6 % of it)
 * @returns {{group: THREE.Group, counts: {curves, prescribed, surface}}}
 */
export function buildCurvesOverlay(mesh, curves, corners, size) {
  const all = curves.map((c) => ({ vertices: c.vertices, closed: Boolean(c.closed), conormals: c.conormals ?? [], conormalsRight: c.conormals_right ?? [] }));
  const loops = boundaryLoops(mesh.faces);
  for (const loop of loops) {
    if (!all.some((c) => c.closed && sameLoop(c.vertices, loop))) all.push({ vertices: loop, closed: true, conormals: [], conormalsRight: [] });
  }
  const normals = vertexNormals(mesh);
  const cornerSet = cornerVertices(mesh, curves, corners);
  const length = 0.06 * size;
  const lines = [], prescribed = [], surface = [];
  for (const c of all) {
    if (c.vertices.length < 2 || c.vertices.some((v) => !mesh.vertices[v])) continue;
    const given = c.conormals.length === c.vertices.length;
    const isBoundary = loops.some((l) => sameLoop(l, c.vertices));
    const conormals = given ? c.conormals : isBoundary ? orientAsBoundary(mesh, c, loops, normals) : [];
    const left = new Map(conormals.map((n, i) => [c.vertices[i], n]));
    const right = new Map(c.conormalsRight.length === c.vertices.length ? c.conormalsRight.map((n, i) => [c.vertices[i], n]) : []);
    const drawn = new Set();
    // Corners are interpolated: the limit curve is one B-spline per chain between corners.
    for (const chain of splitAtCorners(c.vertices, c.closed, cornerSet)) {
      const points = chain.vertices.map((v) => mesh.vertices[v]);
      const polyline = limitCurve(points, chain.closed);
      for (let i = 0; i + 1 < polyline.length; ++i) lines.push(...polyline[i], ...polyline[i + 1]);
      limitCurveVertices(points, chain.closed).forEach((anchor, i) => {
        const v = chain.vertices[i];
        if (drawn.has(v)) return;
        drawn.add(v);
        if (left.has(v)) addSegment(given ? prescribed : surface, anchor, left.get(v), length);
        if (right.has(v)) addSegment(prescribed, anchor, right.get(v), length);
      });
    }
  }
  const group = new THREE.Group();
  const add = (positions, colour, width) => {
    if (!positions.length) return;
    const geometry = new LineSegmentsGeometry().setPositions(positions);
    group.add(new LineSegments2(geometry, new LineMaterial({ color: colour, linewidth: width })));
  };
  add(lines, CURVE_COLOURS.curve, 2.5);
  add(prescribed, CURVE_COLOURS.prescribed, 2);
  add(surface, CURVE_COLOURS.surface, 2);
  return { group, counts: { curves: all.length, prescribed: prescribed.length / 6, surface: surface.length / 6 } };
}

/** The surface's co-normals along a boundary curve, in the direction of its loop (surface on the left). */
function orientAsBoundary(mesh, curve, loops, normals) {
  const loop = loops.find((l) => sameLoop(l, curve.vertices));
  const along = tiltedConormals(mesh, loop, true, 0, normals);
  const at = new Map(loop.map((v, i) => [v, along[i]]));
  return curve.vertices.map((v) => at.get(v));
}

function addSegment(out, anchor, n, length) {
  const l = Math.hypot(n[0], n[1], n[2]);
  if (!(l > 0)) return;  // a zero co-normal means no control at that vertex
  out.push(...anchor, anchor[0] + (n[0] / l) * length, anchor[1] + (n[1] / l) * length, anchor[2] + (n[2] / l) * length);
}
