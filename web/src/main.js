// The page: pick or upload a design, set the flow from the schema's defaults, run it, watch the
// metrics live, inspect and download the result. `?job=ID` opens an existing job (its history
// and result); `?example=NAME` preselects an example; `?api=URL` talks to another origin.
import './style.css';
import { ApiClient, ApiError } from './api.js';
import { loadConnection, saveConnection } from './connection.js';
import { CurvesPanel } from './curves_panel.js';
import { clearProblems, showProblem } from './errors.js';
import { describeExample, examples, flowLabel } from './examples.js';
import { JobMonitor } from './job_monitor.js';
import { FlowFields } from './job_form.js';
import { renderLegend } from './legend.js';
import { parseObj } from './obj.js';
import { MetricsPlot } from './plot.js';
import { SurfaceViewer, webglAvailable } from './viewer.js';

const UPLOAD = '__upload__';
const STOP_REASONS = {
  converged: 'the stop rule (converged)', max_steps: 'the step limit (max_steps)', cancelled: 'cancel',
  diverged: 'divergence', time_limit: 'the time limit',
};
const DEFAULT_EXAMPLE = 'spherical-cap';
const $ = (id) => document.getElementById(id);
const els = {
  form: $('job-form'), formError: $('form-error'), meshSource: $('mesh-source'), objFile: $('obj-file'),
  meshSummary: $('mesh-summary'), name: $('job-name'), curves: $('curves-panel'), flowFields: $('flow-fields'),
  submit: $('submit'), badge: $('job-state'), jobTitle: $('job-title'), cancel: $('cancel'),
  curvature: $('show-curvature'), wireframe: $('show-wireframe'), showCurves: $('show-curves'),
  downloadGlb: $('download-glb'), downloadObj: $('download-obj'), viewport: $('viewport'),
  caption: $('view-caption'), legend: $('view-legend'), plot: $('plot'), summary: $('job-summary'),
  connection: $('connection'), apiBase: $('api-base'), apiKey: $('api-key'), connect: $('api-connect'),
  serverSummary: $('server-summary'),
};

const params = new URLSearchParams(window.location.search);
let client = new ApiClient(loadConnection(params));
let flowFields = null;
let design = null;       // {picked (picker value), name, source (the job's mesh member), mesh (parsed), curves, corners, job?}
let submittedRows = [];  // the curve rows of the last submission, for errors at /curves/i
let resultName = '';

const where = { root: els.form, general: els.formError, resolve: resolvePointer };
const plot = new MetricsPlot(els.plot);
const curvesPanel = new CurvesPanel(els.curves);
const viewer = webglAvailable() ? new SurfaceViewer(els.viewport, { onLegend: (l) => renderLegend(els.legend, l) }) : null;
if (!viewer) els.caption.textContent = 'This browser cannot draw WebGL: the 3D view is off (the rest of the page works).';
const monitor = new JobMonitor({
  client, plot, badge: els.badge, cancelButton: els.cancel,
  onDone: (status) => finished(status),
  onError: (error) => problem(error),
});

// --- Designs ------------------------------------------------------------------------------

function fillPicker() {
  for (const { id } of examples) els.meshSource.append(new Option(`example: ${id}`, id));
  els.meshSource.append(new Option('Upload an OBJ control mesh…', UPLOAD));
}

async function loadExample(id, { show = true } = {}) {
  const entry = examples.find((e) => e.id === id) ?? examples[0];
  if (!entry) return;
  const job = await entry.load();
  els.meshSource.value = entry.id;
  setDesign({ picked: entry.id, name: job.name ?? entry.id, source: job.mesh, mesh: job.mesh, curves: job.curves ?? [], corners: job.corners ?? [], job },
    describeExample(entry.id, job), show);
}

function setDesign(next, summary, show = true) {
  design = next;
  els.name.value = next.name;
  els.meshSummary.textContent = `${summary} · ${next.mesh.faces.filter((f) => f.length === 3).length} triangles, ${next.mesh.faces.filter((f) => f.length === 4).length} quads`;
  curvesPanel.setDesign(next.mesh, next.curves, next.corners);
  if (next.job) flowFields?.setFromJob(next.job);
  if (show && viewer) {
    viewer.showControlMesh(next.mesh, next.curves, next.corners);
    els.caption.textContent = `Control mesh of ${next.name} — run the job to see its limit surface`;
  }
}

async function uploadObj(file) {
  clearProblems(where);
  const text = await file.text();
  try {
    const mesh = parseObj(text);
    els.meshSource.value = UPLOAD;
    setDesign({ picked: UPLOAD, name: file.name.replace(/\.obj$/i, ''), source: { obj: text }, mesh, curves: [], corners: [] },
      `${file.name}: ${mesh.vertices.length} vertices`);
  } catch (error) {
    showProblem({ title: 'Unreadable OBJ', detail: error.message, pointer: '/mesh' }, where);
  }
}

// --- Running ------------------------------------------------------------------------------

function resolvePointer(prefix) {
  const curve = /^\/curves\/(\d+)$/.exec(prefix);
  if (curve) return submittedRows[Number(curve[1])] ?? null;
  if (prefix === '/corners') return els.curves;
  return null;
}

function problem(error) {
  if (error instanceof ApiError) showProblem(error.problem, where);
  else showProblem({ title: 'Error', detail: error.message }, where);
}

async function submit(event) {
  event.preventDefault();
  if (!design || !flowFields) return;
  clearProblems(where);
  const { curves, corners, rowOf } = curvesPanel.read();
  const job = { name: els.name.value, mesh: design.source, ...flowFields.read() };
  if (curves.length) job.curves = curves;
  if (corners.length) job.corners = corners;
  submittedRows = rowOf;
  els.submit.disabled = true;
  try {
    const status = await client.submit(job);
    const url = new URL(window.location.href);
    url.searchParams.set('job', status.id);
    window.history.replaceState(null, '', url);
    follow(status.id, job.name);
  } catch (error) {
    problem(error);
  } finally {
    els.submit.disabled = false;
  }
}

function follow(id, name) {
  resultName = name || id;
  els.jobTitle.textContent = `${name ? `${name} · ` : ''}job ${id}`;
  els.summary.textContent = '';
  els.downloadGlb.disabled = els.downloadObj.disabled = true;
  monitor.follow(id);
}

async function finished(status) {
  const steps = status.progress?.step ?? 0;
  if (status.state === 'succeeded') {
    els.summary.textContent = `succeeded after ${steps} step(s); loading the result…`;
    try {
      await showResult(status.id);
    } catch (error) {
      problem(error);
    }
  } else if (status.state === 'failed') {
    els.summary.textContent = `failed after ${steps} step(s)`;
    if (status.error) showProblem(status.error, where);
  } else {
    els.summary.textContent = `${status.state} after ${steps} step(s)`;
  }
}

async function showResult(id) {
  const [glb, control] = await Promise.all([
    client.result(id, { format: 'glb' }),
    client.result(id, { format: 'obj', surface: 'control' }),
  ]);
  els.downloadGlb.disabled = els.downloadObj.disabled = false;
  if (!viewer) return;
  const controlMesh = parseObj(new TextDecoder().decode(control));
  const gltf = await viewer.parse(glb);
  const extras = gltf.parser.json.asset?.extras ?? {};
  const job = extras.job ?? {};
  viewer.showResult(gltf, controlMesh, job.curves ?? [], job.corners ?? []);
  const m = extras.metrics ?? {};
  const level = job.output?.level ?? '';
  els.caption.textContent = `Limit surface of ${extras.name || id}${level !== '' ? ` (tessellation level ${level})` : ''} — drag to orbit, wheel to zoom`;
  els.summary.textContent = [
    (job.flow?.type ?? 'none') === 'none'
      ? 'the limit surface of the control mesh (no flow)'
      : `${flowLabel(job.flow.type)}: ${m.steps ?? 0} step(s), stopped by ${STOP_REASONS[extras.stop_reason] ?? extras.stop_reason ?? '—'}`,
    m.area !== undefined && `area ${m.area.toPrecision(6)}`,
    m.willmore_energy !== undefined && `∫H² dA ${m.willmore_energy.toPrecision(6)}`,
    m.max_abs_mean_curvature !== undefined && `max |H| ${m.max_abs_mean_curvature.toPrecision(4)}`,
    m.volume !== undefined && `volume ${m.volume.toPrecision(6)}`,
    m.quadrature_level !== undefined && `(final figures at quadrature level ${m.quadrature_level})`,
  ].filter(Boolean).join(' · ');
}

async function download(format) {
  const id = monitor.id;
  if (!id) return;
  try {
    const bytes = await client.result(id, { format });
    const type = format === 'glb' ? 'model/gltf-binary' : 'model/obj';
    const url = URL.createObjectURL(new Blob([bytes], { type }));
    const a = Object.assign(document.createElement('a'), { href: url, download: `${resultName.replace(/[^\w.-]+/g, '_')}.${format}` });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  } catch (error) {
    problem(error);
  }
}

// --- Server -------------------------------------------------------------------------------

async function connect() {
  clearProblems(where);
  els.submit.disabled = true;
  let info, schema;
  try {
    [info, schema] = await Promise.all([client.info(), client.schema('job.schema.json')]);
  } catch (error) {
    els.connection.open = true;
    els.serverSummary.textContent = '(not connected)';
    const p = error instanceof ApiError ? error.problem : { title: 'Error', detail: error.message };
    const field = p.status === 401 ? 'connection/key' : 'connection/base';
    showProblem({ ...p, pointer: field }, { root: els.connection, general: els.formError });
    return false;
  }
  els.serverSummary.textContent = `subflow ${info.version}${client.baseUrl ? ` at ${client.baseUrl}` : ''}`;
  flowFields = new FlowFields(els.flowFields, schema, info.flows ?? []);
  if (design?.job) flowFields.setFromJob(design.job);
  els.submit.disabled = false;
  return true;
}

function wire() {
  fillPicker();
  els.meshSource.addEventListener('change', () => {
    if (els.meshSource.value === UPLOAD) els.objFile.click();
    else loadExample(els.meshSource.value);
  });
  // A closed file dialog leaves the picker on the design still shown.
  els.objFile.addEventListener('cancel', () => { els.meshSource.value = design?.picked ?? ''; });
  els.objFile.addEventListener('change', () => { if (els.objFile.files[0]) uploadObj(els.objFile.files[0]); });
  els.form.addEventListener('submit', submit);
  els.downloadGlb.addEventListener('click', () => download('glb'));
  els.downloadObj.addEventListener('click', () => download('obj'));
  const toggles = () => viewer?.setOptions({ curvature: els.curvature.checked, wireframe: els.wireframe.checked, curves: els.showCurves.checked });
  for (const t of [els.curvature, els.wireframe, els.showCurves]) t.addEventListener('change', toggles);
  els.apiBase.value = client.baseUrl;
  els.apiKey.value = client.apiKey;
  els.connect.addEventListener('click', async () => {
    saveConnection({ baseUrl: els.apiBase.value.trim(), apiKey: els.apiKey.value.trim() });
    client = new ApiClient({ baseUrl: els.apiBase.value.trim(), apiKey: els.apiKey.value.trim() });
    monitor.client = client;
    if (await connect()) els.connection.open = false;
  });
}

async function start() {
  wire();
  const jobId = params.get('job');
  await loadExample(params.get('example') ?? DEFAULT_EXAMPLE, { show: !jobId });
  if (!(await connect())) return;
  if (jobId) {
    try {
      const status = await client.status(jobId);
      // A job made from an example (the demo's) shows that example's design in the form.
      const example = examples.find((e) => e.id === status.name);
      if (example) await loadExample(example.id);
      else els.caption.textContent = `Job ${jobId}: its surface appears when it has finished`;
      follow(jobId, status.name);
    } catch (error) {
      problem(error);
    }
  }
}

start();
