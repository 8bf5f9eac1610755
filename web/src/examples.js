// The shipped example jobs (examples/*.json), bundled at build time: each becomes its own chunk
// loaded when picked, so the page needs no extra API endpoint and no network beyond the API.

const loaders = import.meta.glob('../../examples/*.json', { import: 'default' });

/** [{id: 'catenoid', load: () => Promise<job>}], sorted by id. */
export const examples = Object.entries(loaders)
  .map(([path, load]) => ({ id: path.split('/').pop().replace(/\.json$/, ''), load }))
  .sort((a, b) => a.id.localeCompare(b.id));

const FLOW_NAMES = { none: 'limit surface', mean_curvature: 'mean curvature flow', willmore: 'Willmore flow' };

/** "spherical-cap — Willmore flow, 145 vertices" for the picker. */
export function describeExample(id, job) {
  const flow = FLOW_NAMES[job.flow?.type ?? 'none'] ?? job.flow.type;
  const n = job.mesh?.vertices?.length;
  return `${id} — ${flow}${n ? `, ${n} vertices` : ''}`;
}

export function flowLabel(type) { return FLOW_NAMES[type] ?? type; }
