// The 3D view (three.js, orbit controls): the control mesh of a design before it runs, then the
// result's limit surface from the server's glb, whose triangle-patch and quad-patch primitives
// carry the seed's colours (yellow, grey) as materials. Overlays: mean-curvature colouring from
// the glb's _MEAN_CURVATURE attribute, the control mesh as a wireframe, and the sharp curves
// with their co-normals (curves_overlay.js). Renders on demand, not in a loop.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { buildCurvesOverlay } from './curves_overlay.js';
import { curvatureColours } from './curvature_colours.js';

export const BACKGROUND = 0xeef0f3;
// The glb's materials (engine/io/gltf.cpp), for the control mesh before there is a result.
export const TRIANGLE_PATCH = new THREE.Color().setRGB(0.95, 0.8, 0.1);
export const QUAD_PATCH = new THREE.Color().setRGB(0.6, 0.6, 0.6);

export class SurfaceViewer {
  /** @param {HTMLElement} container @param {{onLegend: (legend: object) => void}} hooks */
  constructor(container, { onLegend = () => {} } = {}) {
    this.container = container;
    this.onLegend = onLegend;
    this.options = { curvature: false, wireframe: true, curves: true };
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    container.prepend(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(BACKGROUND);
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.01, 100);
    this.camera.up.set(0, 0, 1);  // the examples are modelled z-up
    this.scene.add(this.camera, new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
    const key = new THREE.DirectionalLight(0xffffff, 1.8);
    key.position.set(1, 1.5, 2);  // follows the camera: the side one looks at is lit
    this.camera.add(key);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.layers = { surface: new THREE.Group(), wireframe: new THREE.Group(), curves: new THREE.Group() };
    for (const group of Object.values(this.layers)) this.scene.add(group);
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const { clientWidth: w, clientHeight: h } = this.container;
    if (!w || !h) return;
    this.renderer.setSize(w, h, false);  // the canvas's CSS size is the container's (style.css)
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() { this.renderer.render(this.scene, this.camera); }

  /** The design before it runs: its control mesh, faces coloured by kind, flat shaded. */
  showControlMesh(mesh, curves, corners = []) {
    const positions = [], colours = [];
    for (const f of mesh.faces) {
      const colour = f.length === 3 ? TRIANGLE_PATCH : QUAD_PATCH;
      for (const tri of f.length === 3 ? [f] : [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]) {
        for (const v of tri) {
          positions.push(...mesh.vertices[v]);
          colours.push(colour.r, colour.g, colour.b);
        }
      }
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
    geometry.setAttribute('color', new THREE.Float32BufferAttribute(colours, 3));
    geometry.computeVertexNormals();
    const material = new THREE.MeshStandardMaterial({
      vertexColors: true, flatShading: true, side: THREE.DoubleSide, roughness: 0.7, metalness: 0,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
    });
    this.setSurface(new THREE.Mesh(geometry, material), { result: false, curvatureRange: null });
    this.setOverlays(mesh, curves, corners);
    this.frame();
  }

  /** A glb (ArrayBuffer) as three.js objects; gltf.parser.json is the glTF document (asset.extras). */
  parse(glb) { return new GLTFLoader().parseAsync(glb, ''); }

  /**
   * The result: the limit surface of a parsed glb, and the final control mesh (for the
   * wireframe and the curves; the same vertex numbering as the job's mesh).
   */
  showResult(gltf, controlMesh, curves, corners = []) {
    const meshes = [];
    gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
    const ramp = curvatureColours(meshes.map((m) => m.geometry.getAttribute('_mean_curvature')).filter(Boolean));
    for (const m of meshes) {
      m.userData.plain = m.material;
      const colours = ramp?.colours.get(m.geometry.getAttribute('_mean_curvature'));
      if (colours) {
        m.geometry.setAttribute('color', colours);
        m.userData.curvature = new THREE.MeshStandardMaterial({ vertexColors: true, side: THREE.DoubleSide, roughness: 0.6, metalness: 0 });
      }
    }
    this.setSurface(gltf.scene, { result: true, curvatureRange: ramp && { low: -ramp.limit, high: ramp.limit } });
    this.setOverlays(controlMesh, curves, corners);
    this.frame();
  }

  setSurface(object, { result, curvatureRange }) {
    dispose(this.layers.surface);
    this.layers.surface.add(object);
    this.hasResult = result;
    this.curvatureRange = curvatureRange;
  }

  setOverlays(mesh, curves, corners) {
    dispose(this.layers.wireframe);
    dispose(this.layers.curves);
    const edges = new Set(), positions = [];
    for (const f of mesh.faces) {
      f.forEach((a, k) => {
        const b = f[(k + 1) % f.length];
        const key = a < b ? `${a},${b}` : `${b},${a}`;
        if (edges.has(key)) return;
        edges.add(key);
        positions.push(...mesh.vertices[a], ...mesh.vertices[b]);
      });
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
    this.layers.wireframe.add(new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: 0x2c3440, transparent: true, opacity: 0.55 })));
    geometry.computeBoundingBox();
    this.box = geometry.boundingBox.clone();
    const overlay = buildCurvesOverlay(mesh, curves, corners, this.box.getSize(new THREE.Vector3()).length());
    this.layers.curves.add(overlay.group);
    this.curveCounts = overlay.counts;
    this.apply();
  }

  /** Options: {curvature, wireframe, curves} booleans; missing ones stay as they are. */
  setOptions(options) {
    Object.assign(this.options, options);
    this.apply();
  }

  apply() {
    this.layers.wireframe.visible = this.options.wireframe;
    this.layers.curves.visible = this.options.curves;
    this.layers.surface.traverse((o) => {
      if (o.isMesh && o.userData.plain) o.material = this.options.curvature && o.userData.curvature ? o.userData.curvature : o.userData.plain;
    });
    this.onLegend({
      result: this.hasResult,
      curvature: this.options.curvature && this.curvatureRange ? this.curvatureRange : null,
      curves: this.options.curves ? this.curveCounts : null,
    });
    this.render();
  }

  /**
   * Points the camera at the whole model, from above and in front (z up), as close as lets the
   * corners of its bounding box fill 80 % of the view (a flat disk fills the view, not only its
   * bounding sphere would).
   */
  frame() {
    const box = new THREE.Box3().setFromObject(this.layers.surface).union(this.box ?? new THREE.Box3());
    if (box.isEmpty()) return;
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const direction = new THREE.Vector3(0.75, -1.25, 0.95).normalize();
    const corners = [0, 1, 2, 3, 4, 5, 6, 7].map((i) => new THREE.Vector3(
      i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z));
    let distance = Math.max(sphere.radius, 1e-6) / Math.sin(THREE.MathUtils.degToRad(this.camera.fov / 2));
    this.controls.target.copy(sphere.center);
    for (let pass = 0; pass < 4; ++pass) {  // the projected size shrinks about as 1 / distance
      this.camera.position.copy(sphere.center).addScaledVector(direction, distance);
      this.camera.near = distance / 100;
      this.camera.far = distance * 10;
      this.camera.updateProjectionMatrix();
      this.camera.lookAt(sphere.center);
      this.camera.updateMatrixWorld();
      const extent = Math.max(...corners.map((c) => { const p = c.clone().project(this.camera); return Math.max(Math.abs(p.x), Math.abs(p.y)); }));
      distance *= Math.min(Math.max(extent / 0.8, 0.5), 2);
    }
    this.camera.position.copy(sphere.center).addScaledVector(direction, distance);
    this.camera.near = distance / 100;
    this.camera.far = distance * 10;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.render();
  }
}

function dispose(group) {
  group.traverse((o) => {
    o.geometry?.dispose();
    for (const m of new Set([o.material, o.userData?.plain, o.userData?.curvature].flat())) m?.dispose?.();
  });
  group.clear();
}

/** Whether this browser can draw WebGL at all (else the page says so instead of a blank view). */
export function webglAvailable() {
  try {
    const canvas = document.createElement('canvas');
    return Boolean(canvas.getContext('webgl2') || canvas.getContext('webgl'));
  } catch {
    return false;
  }
}
