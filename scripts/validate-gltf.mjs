#!/usr/bin/env node
// Runs the Khronos glTF-Validator (npm gltf-validator, installed by scripts/setup) on each
// file given and prints one summary line per file, then its errors and warnings indented.
// External resources are refused: Subflow's files are self-contained (GLB or embedded base64).
// Exit status: 0 if no file has errors, 1 if some file has errors, 2 on usage/IO failure.
//
//   node scripts/validate-gltf.mjs OUT.glb OUT.gltf ...

import { readFile } from 'node:fs/promises';
import { basename } from 'node:path';
import * as validator from 'gltf-validator';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate-gltf.mjs FILE.(glb|gltf)...');
  process.exit(2);
}

const severities = ['error', 'warning', 'info', 'hint'];
let failed = false;
let broken = false;

for (const file of files) {
  let report;
  try {
    const bytes = new Uint8Array(await readFile(file));
    report = await validator.validateBytes(bytes, {
      uri: basename(file),
      maxIssues: 0,  // unlimited
      writeTimestamp: false,
      externalResourceFunction: (uri) =>
        Promise.reject(new Error(`external resource not allowed: ${uri}`)),
    });
  } catch (e) {
    console.log(`${file}: FAILED to validate: ${e instanceof Error ? e.message : e}`);
    broken = true;
    continue;
  }
  const { numErrors, numWarnings, numInfos, numHints } = report.issues;
  if (numErrors > 0) failed = true;
  console.log(
    `${file}: ${numErrors > 0 ? 'INVALID' : 'valid'} ` +
      `errors=${numErrors} warnings=${numWarnings} infos=${numInfos} hints=${numHints} ` +
      `(glTF-Validator ${report.validatorVersion})`);
  for (const m of report.issues.messages) {
    if (m.severity <= 1) {
      console.log(`  ${severities[m.severity]} ${m.code} at ${m.pointer ?? m.offset ?? '?'}: ${m.message}`);
    }
  }
}

process.exit(broken ? 2 : failed ? 1 : 0);
