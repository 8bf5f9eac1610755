// The design's curves: every boundary loop of the mesh (a boundary curve whether listed or not,
// API.md) with its co-normal control for the Willmore flow, and the example's inner feature
// curves as given. Builds the job's `curves` and `corners`, and says which row each submitted
// curve came from, so an error at /curves/3/... is shown on that row.
import { boundaryLoops, cornerVertices, sameLoop, tiltedConormals, vertexNormals } from './mesh_topology.js';

const MODES = [
  ['free', 'free (H = 0 at the curve)'],
  ['given', 'as in the example'],
  ['tilt', 'tangent plane, tilted'],
];

export class CurvesPanel {
  constructor(container) {
    this.container = container;
    this.rows = [];
  }

  /**
   * @param {{vertices: number[][], faces: number[][]}} mesh the control mesh (parsed)
   * @param {object[]} curves the example's `curves` ([] for an upload)
   * @param {number[]} corners the example's `corners`
   */
  setDesign(mesh, curves = [], corners = []) {
    this.mesh = mesh;
    this.corners = corners;
    this.normals = vertexNormals(mesh);
    this.cornerSet = cornerVertices(mesh, curves, corners);
    const loops = boundaryLoops(mesh.faces);
    const used = new Set();
    this.rows = loops.map((loop, k) => {
      const index = curves.findIndex((c, i) => !used.has(i) && c.closed && sameLoop(c.vertices, loop));
      if (index >= 0) used.add(index);
      return { kind: 'boundary', label: `Boundary loop ${k + 1}`, loop, curve: index >= 0 ? curves[index] : null };
    });
    curves.forEach((curve, i) => {
      if (!used.has(i)) this.rows.push({ kind: 'feature', label: `Feature curve ${i + 1}`, curve });
    });
    this.render();
  }

  render() {
    this.container.replaceChildren();
    if (!this.rows.length) {
      this.container.append(hint('A closed mesh without feature curves: nothing to mark.'));
      return;
    }
    for (const row of this.rows) this.container.append(this.renderRow(row));
    this.container.append(hint('Mesh boundaries are always curves (their points stay fixed). Co-normals steer the Willmore flow only (G1 control, seed eq. (2)).'));
    if (this.corners.length) this.container.append(hint(`${this.corners.length} corner vertex(es) from the example are kept.`));
  }

  renderRow(row) {
    const el = document.createElement('div');
    el.className = 'curve-row';
    row.element = el;
    const n = (row.loop ?? row.curve.vertices).length;
    const head = document.createElement('div');
    head.className = 'curve-head';
    const title = document.createElement('strong');
    title.textContent = `${row.label} · ${n} vertices`;
    const kind = document.createElement('label');
    kind.className = 'curve-kind';
    const check = document.createElement('input');
    check.type = 'checkbox';
    check.checked = true;
    check.disabled = true;  // the server makes mesh boundaries curves; inner curves come from the example
    kind.append(check, row.kind === 'boundary' ? ' curve (mesh boundary)' : ` ${row.curve.closed ? 'closed' : 'open'} sharp curve`);
    head.append(title, kind);
    el.append(head);

    if (row.kind === 'feature') {
      const given = row.curve.conormals?.length || row.curve.conormals_right?.length;
      el.append(hint(given ? 'co-normals as in the example' : 'no co-normal control'));
      return el;
    }
    const field = document.createElement('div');
    field.className = 'field';
    const select = document.createElement('select');
    select.setAttribute('aria-label', `${row.label} co-normals`);
    for (const [value, text] of MODES) {
      if (value === 'given' && !row.curve?.conormals?.length) continue;
      select.append(new Option(text, value));
    }
    select.value = row.curve?.conormals?.length ? 'given' : 'free';
    const label = document.createElement('label');
    label.textContent = 'co-normals';
    field.append(label, select);
    const tiltField = document.createElement('div');
    tiltField.className = 'field';
    const tiltLabel = document.createElement('label');
    tiltLabel.textContent = 'tilt (°)';
    tiltLabel.title = "degrees below the control mesh's tangent plane: 0 keeps the surface's own co-normals (G1 with the mesh as it is), 30 is spherical-cap's";
    const tilt = document.createElement('input');
    tilt.type = 'number';
    tilt.step = 'any';
    tilt.value = '30';
    tiltField.append(tiltLabel, tilt);
    const sync = () => { tiltField.hidden = select.value !== 'tilt'; };
    select.addEventListener('change', sync);
    sync();
    row.mode = () => select.value;
    row.tilt = () => Number(tilt.value) || 0;
    el.append(field, tiltField);
    return el;
  }

  /** {curves, corners, rowOf: curve index -> row element} of the job to submit. */
  read() {
    const curves = [];
    const rowOf = [];
    for (const row of this.rows) {
      let curve = null;
      if (row.kind === 'feature') curve = row.curve;
      else if (row.mode() === 'given') curve = row.curve;
      else if (row.mode() === 'tilt') {
        curve = { vertices: row.loop, closed: true, conormals: tiltedConormals(this.mesh, row.loop, true, row.tilt(), this.normals, this.cornerSet) };
      } else if (row.curve) {
        curve = { ...row.curve };  // listed in the example: keep it, without normal control
        delete curve.conormals;
      }
      if (curve) {
        curves.push(curve);
        rowOf.push(row.element);
      }
    }
    return { curves, corners: this.corners, rowOf };
  }
}

function hint(text) {
  const p = document.createElement('p');
  p.className = 'hint';
  p.textContent = text;
  return p;
}
