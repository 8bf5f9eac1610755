// Runs npm ajv-cli (JSON Schema 2020-12, its bundled ajv; scripts/setup installs it into
// scripts/node_modules) on data files and returns its verdict per file. Shared by the
// conformance scripts beside this one.

import { spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const repo = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const schemaDir = join(repo, 'proto-schemas');
const cli = join(repo, 'scripts/node_modules/ajv-cli/dist/index.js');

/// The schema's $id → file, for every schema of proto-schemas/ (they reference each other by $id).
export const schemaFiles = ['job', 'job-status', 'metrics-event', 'problem'].map((name) => join(schemaDir, `${name}.schema.json`));

function escapeToken(token) {
  return String(token).replaceAll('~', '~0').replaceAll('/', '~1');
}

/// Where an ajv error puts the blame, as a JSON pointer into the data: for a missing or an
/// unknown member the member itself (ajv reports the object holding it), else the value.
export function blamedPointer(error) {
  if (error.keyword === 'required') return `${error.instancePath}/${escapeToken(error.params.missingProperty)}`;
  if (error.keyword === 'additionalProperties') return `${error.instancePath}/${escapeToken(error.params.additionalProperty)}`;
  return error.instancePath;
}

/// Validates each of `files` against `schema` with ajv-cli: its default options (ajv's strict
/// mode, which refuses unknown keywords and formats; numbers must be finite, so one that
/// overflows a double is not a number), all errors reported, the other proto-schemas available
/// as references and ajv-formats for `format`.
/// Returns Map(file → {valid, errors}); throws if ajv-cli is missing or gives no verdict for a file.
export function ajvValidate(schema, files) {
  if (!existsSync(cli)) throw new Error(`${cli} is missing: run scripts/setup (npm ci in scripts/)`);
  const refs = schemaFiles.filter((f) => f !== schema).flatMap((f) => ['-r', f]);
  const args = [cli, 'validate', '--spec=draft2020', '--allow-union-types', '--all-errors',
    '--errors=line', '-c', 'ajv-formats', '-s', schema, ...refs, ...files.flatMap((f) => ['-d', f])];
  const run = spawnSync(process.execPath, args, { encoding: 'utf8', maxBuffer: 64 << 20 });
  const verdicts = new Map();
  for (const line of run.stdout.split('\n')) {
    const m = /^(.*) valid$/.exec(line);
    if (m) verdicts.set(m[1], { valid: true, errors: [] });
  }
  // Invalid files: "FILE invalid" on stderr, then the errors as one JSON line.
  const lines = run.stderr.split('\n');
  for (let i = 0; i < lines.length; ++i) {
    const m = /^(.*) invalid$/.exec(lines[i]);
    if (m && lines[i + 1]?.startsWith('[')) verdicts.set(m[1], { valid: false, errors: JSON.parse(lines[++i]) });
  }
  const missing = files.filter((f) => !verdicts.has(f));
  if (missing.length)
    throw new Error(`ajv-cli gave no verdict for ${missing.join(', ')} (exit ${run.status}):\n${run.stdout}${run.stderr}`);
  return verdicts;
}
