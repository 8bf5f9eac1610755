#!/usr/bin/env node
// Job-schema conformance (CTest conformance.job_schema): every job request in cases/ goes
// through the C++ parser (subflow_conformance_verdicts, i.e. parse_job_text) and through npm
// ajv-cli against proto-schemas/job.schema.json, and the verdicts must agree:
//   valid-*.json             accepted by both;
//   invalid-geometry-*.json  schema-valid for ajv, 422 unusable-geometry for C++ (index out of
//                            range, non-manifold, ...: beyond what JSON Schema can say);
//   invalid-*.json (others)  refused by ajv, 400 invalid-job for C++.
// Every C++ problem pointer must name a real place in the document (or, for a missing member,
// a real parent), and a 400's pointer must be at or below a place ajv also blames.
//
//   node tests/conformance/compare.mjs BUILD/subflow_conformance_verdicts

import { spawnSync } from 'node:child_process';
import { readdirSync, readFileSync } from 'node:fs';
import { basename, dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { createChecks } from '../../scripts/checks.mjs';
import { ajvValidate, blamedPointer, schemaDir } from './ajv.mjs';

const verdictsProgram = process.argv[2];
if (!verdictsProgram) {
  console.error('usage: node compare.mjs PATH/TO/subflow_conformance_verdicts');
  process.exit(2);
}
const casesDir = join(dirname(fileURLToPath(import.meta.url)), 'cases');
const files = readdirSync(casesDir).filter((f) => f.endsWith('.json')).sort().map((f) => join(casesDir, f));

function expectedVerdict(name) {
  if (name.startsWith('valid-')) return 'accept';
  if (name.startsWith('invalid-geometry-')) return '422';
  if (name.startsWith('invalid-')) return '400';
  return undefined;
}

/// The value at an RFC 6901 pointer, or undefined when there is none.
function at(doc, pointer) {
  if (pointer === '') return doc;
  if (!pointer.startsWith('/')) return undefined;
  let node = doc;
  for (const raw of pointer.slice(1).split('/')) {
    const token = raw.replaceAll('~1', '/').replaceAll('~0', '~');
    if (Array.isArray(node)) {
      if (!/^(0|[1-9][0-9]*)$/.test(token) || Number(token) >= node.length) return undefined;
      node = node[Number(token)];
    } else if (node !== null && typeof node === 'object' && Object.hasOwn(node, token)) {
      node = node[token];
    } else {
      return undefined;
    }
  }
  return node;
}
const parentOf = (pointer) => pointer.slice(0, Math.max(0, pointer.lastIndexOf('/')));

const cpp = new Map();
{
  const run = spawnSync(verdictsProgram, files, { encoding: 'utf8', maxBuffer: 64 << 20 });
  if (run.status !== 0) {
    console.error(`${verdictsProgram} failed (exit ${run.status}):\n${run.stderr}`);
    process.exit(1);
  }
  for (const line of run.stdout.split('\n').filter(Boolean)) {
    const v = JSON.parse(line);
    cpp.set(v.case, v);
  }
}
const ajv = ajvValidate(join(schemaDir, 'job.schema.json'), files);

const { check, finish } = createChecks();
const counts = { accept: 0, 400: 0, 422: 0 };
for (const file of files) {
  const name = basename(file);
  const expected = expectedVerdict(name);
  const c = cpp.get(name);
  const a = ajv.get(file);
  const problems = [];
  if (!expected) problems.push('the name must start with valid-, invalid-geometry- or invalid-');
  if (!c) problems.push('no C++ verdict');
  else if (c.verdict !== expected) problems.push(`C++ says ${c.verdict} (${c.pointer ?? ''}: ${c.detail}), expected ${expected}`);
  const schemaValid = expected !== '400';
  if (a.valid !== schemaValid)
    problems.push(`ajv says ${a.valid ? 'valid' : 'invalid'}, expected ${schemaValid ? 'valid' : 'invalid'}` +
      (a.valid ? '' : `: ${a.errors.map((e) => `${blamedPointer(e)} ${e.message}`).join('; ')}`));
  if (c && (c.verdict === '400' || c.verdict === '422')) {
    const doc = JSON.parse(readFileSync(file, 'utf8'));
    if (typeof c.pointer !== 'string') problems.push('C++ problem without a pointer');
    else if (at(doc, c.pointer) === undefined && at(doc, parentOf(c.pointer)) === undefined)
      problems.push(`C++ pointer ${c.pointer} names neither a place in the document nor its parent`);
    if (c.verdict === '400' && !a.valid) {
      const blamed = a.errors.map(blamedPointer);
      if (!blamed.some((p) => c.pointer === p || c.pointer.startsWith(`${p}/`)))
        problems.push(`C++ blames ${c.pointer}, ajv blames only ${[...new Set(blamed)].join(', ')}`);
    }
  }
  if (c && c.verdict in counts) ++counts[c.verdict];
  check(!problems.length, problems.length ? `${name}\n  ${problems.join('\n  ')}`
    : `${name}: C++ ${c.verdict}${c.pointer ? ` at ${c.pointer}` : ''}, ajv ${a.valid ? 'valid' : 'invalid'}`);
}
// A corpus that lost a kind of case would pass vacuously.
for (const [verdict, n] of Object.entries(counts))
  check(n >= 10, `the corpus has ${n} cases with C++ verdict ${verdict} (want >= 10)`);
finish();
