#!/usr/bin/env node
// Documents the code emits (CTest conformance.documents): subflow_conformance_samples writes job
// status resources, metrics events, problem bodies and normalised jobs produced by the real
// registry, runner, HTTP routes and serialisers; each must validate with npm ajv-cli against its
// schema in proto-schemas/. A broken copy of one document of each kind must fail, so a
// validator that accepted anything would not pass.
//
//   node tests/conformance/documents.mjs BUILD/subflow_conformance_samples OUTDIR

import { spawnSync } from 'node:child_process';
import { mkdirSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { basename, join } from 'node:path';
import { createChecks } from '../../scripts/checks.mjs';
import { ajvValidate, blamedPointer, schemaDir } from './ajv.mjs';

const [samplesProgram, outDir] = process.argv.slice(2);
if (!samplesProgram || !outDir) {
  console.error('usage: node documents.mjs PATH/TO/subflow_conformance_samples OUTDIR');
  process.exit(2);
}
rmSync(outDir, { recursive: true, force: true });
mkdirSync(outDir, { recursive: true });
const run = spawnSync(samplesProgram, [outDir], { encoding: 'utf8' });
if (run.status !== 0) {
  console.error(`${samplesProgram} failed (exit ${run.status}):\n${run.stderr}`);
  process.exit(1);
}

// File prefix → schema, how many samples at least, and how to break one.
const kinds = {
  status: { schema: 'job-status', min: 10, breakIt: (d) => { delete d.links; } },
  metrics: { schema: 'metrics-event', min: 5, breakIt: (d) => { d.area = -1; } },
  problem: { schema: 'problem', min: 8, breakIt: (d) => { d.status = 200; } },
  job: { schema: 'job', min: 3, breakIt: (d) => { d.flow.time_step = 0; } },
};

const { check, finish } = createChecks();
const samples = readdirSync(outDir).filter((f) => f.endsWith('.json')).sort();
const read = (file) => JSON.parse(readFileSync(join(outDir, file), 'utf8'));

for (const [prefix, kind] of Object.entries(kinds)) {
  const files = samples.filter((f) => f.startsWith(`${prefix}-`)).map((f) => join(outDir, f));
  check(files.length >= kind.min, `${files.length} ${prefix} documents (want >= ${kind.min})`);
  if (!files.length) continue;
  const broken = join(outDir, `broken-${prefix}.json`);
  const doc = read(basename(files[0]));
  kind.breakIt(doc);
  writeFileSync(broken, JSON.stringify(doc));
  const verdicts = ajvValidate(join(schemaDir, `${kind.schema}.schema.json`), [...files, broken]);
  for (const file of files) {
    const v = verdicts.get(file);
    check(v.valid, `${basename(file)} against ${kind.schema}.schema.json` +
      (v.valid ? '' : `: ${v.errors.map((e) => `${blamedPointer(e)} ${e.message}`).join('; ')}`));
  }
  check(!verdicts.get(broken).valid, `a broken ${prefix} document is refused`);
}

// The samples must cover what the schemas describe, not only the easy cases.
const statuses = samples.filter((f) => f.startsWith('status-')).map(read);
for (const state of ['queued', 'running', 'succeeded', 'failed', 'cancelled'])
  check(statuses.some((s) => s.state === state), `a status in state ${state}`);
check(statuses.some((s) => s.last_metrics !== null && s.cache !== null), 'a status with last_metrics and cache');
check(statuses.some((s) => s.error !== null), 'a status with an error');
const metrics = samples.filter((f) => f.startsWith('metrics-')).map(read);
check(metrics.some((m) => 'volume' in m) && metrics.some((m) => !('volume' in m)), 'metrics with and without volume');
check(samples.filter((f) => f.startsWith('problem-')).map(read).some((p) => 'pointer' in p), 'a problem with a pointer');

finish();
