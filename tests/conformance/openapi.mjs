#!/usr/bin/env node
// proto-schemas/openapi.yaml (CTest conformance.openapi): parses as YAML 1.2 without duplicate
// keys, is OpenAPI 3.1, every $ref resolves (local ones inside the document, absolute ones to
// the $id of a schema in proto-schemas/), every inline schema compiles with ajv (JSON Schema
// 2020-12, the dialect of OpenAPI 3.1), every path template's {parameter} is declared, and
// the endpoints of API.md are all there.
//
//   node tests/conformance/openapi.mjs [OPENAPI.yaml]   (default proto-schemas/openapi.yaml)

import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';
import { createChecks } from '../../scripts/checks.mjs';
import { repo, schemaDir, schemaFiles } from './ajv.mjs';

// The npm tooling lives in scripts/node_modules (scripts/setup); ajv is the one ajv-cli bundles.
const require = createRequire(join(repo, 'scripts/package.json'));
const YAML = require('yaml');
const Ajv2020 = require('ajv/dist/2020').default;
const addFormats = require('ajv-formats').default ?? require('ajv-formats');

const { check, finish } = createChecks({ quiet: true });

const text = readFileSync(process.argv[2] ?? join(schemaDir, 'openapi.yaml'), 'utf8');
const parsed = YAML.parseDocument(text, { uniqueKeys: true, strict: true, prettyErrors: true });
for (const e of [...parsed.errors, ...parsed.warnings]) check(false, `openapi.yaml: ${e.message}`);
const doc = parsed.toJS();
check(/^3\.1\.\d+$/.test(doc?.openapi ?? ''), `openapi: ${doc?.openapi} (want 3.1.x)`);

const schemas = new Map(schemaFiles.map((f) => {
  const s = JSON.parse(readFileSync(f, 'utf8'));
  return [s.$id, s];
}));

function resolvePointer(root, fragment) {
  let node = root;
  for (const raw of fragment.split('/').slice(1)) {
    const token = decodeURIComponent(raw).replaceAll('~1', '/').replaceAll('~0', '~');
    if (node === null || typeof node !== 'object' || !Object.hasOwn(node, token)) return undefined;
    node = node[token];
  }
  return node;
}

/// Every object in the tree with its location, depth first.
function* walk(node, where = '#') {
  if (node === null || typeof node !== 'object') return;
  yield [node, where];
  for (const [k, v] of Object.entries(node)) yield* walk(v, `${where}/${k.replaceAll('~', '~0').replaceAll('/', '~1')}`);
}

const deref = (node) => (node && node.$ref?.startsWith('#') ? resolvePointer(doc, node.$ref.slice(1)) : node);

let refs = 0;
for (const [node, where] of walk(doc)) {
  if (typeof node.$ref !== 'string') continue;
  ++refs;
  const [base, fragment = ''] = node.$ref.split('#');
  const target = base === '' ? doc : schemas.get(base);
  check(target !== undefined, `${where}: $ref ${node.$ref} names no document (proto-schemas $ids: ${[...schemas.keys()].join(', ')})`);
  if (target !== undefined && fragment)
    check(resolvePointer(target, fragment) !== undefined, `${where}: $ref ${node.$ref} does not resolve`);
}
check(refs >= 20, `${refs} $refs (want >= 20)`);

// Inline schemas: the values of `schema` in parameters, headers and media types, and components.schemas.
const ajv = new Ajv2020({ strict: true, strictRequired: false, allowUnionTypes: true });
addFormats(ajv);
for (const s of schemas.values()) ajv.addSchema(s);
let compiled = 0;
const inline = [...walk(doc)].filter(([, where]) => /\/schema$/.test(where)).map(([node, where]) => [node, where]);
for (const [name, s] of Object.entries(doc.components?.schemas ?? {})) inline.push([s, `#/components/schemas/${name}`]);
for (const [node, where] of inline) {
  try {
    ajv.compile(node);
    ++compiled;
  } catch (e) {
    check(false, `${where}: schema does not compile: ${e.message}`);
  }
}
check(compiled >= 20, `${compiled} inline schemas compiled (want >= 20)`);

// Path templates: each {name} is a path parameter of the path or of every operation.
const methods = ['get', 'put', 'post', 'delete', 'options', 'head', 'patch', 'trace'];
for (const [path, item] of Object.entries(doc.paths ?? {})) {
  const names = [...path.matchAll(/\{([^}]+)\}/g)].map((m) => m[1]);
  const declared = (params) => (params ?? []).map(deref).filter((p) => p?.in === 'path').map((p) => p.name);
  for (const method of methods.filter((m) => item[m])) {
    const op = item[method];
    check(op.responses && Object.keys(op.responses).length > 0, `${method.toUpperCase()} ${path}: no responses`);
    const have = new Set([...declared(item.parameters), ...declared(op.parameters)]);
    for (const n of names) check(have.has(n), `${method.toUpperCase()} ${path}: path parameter {${n}} not declared`);
  }
}
const operationIds = [...walk(doc.paths)].map(([n]) => n.operationId).filter(Boolean);
check(new Set(operationIds).size === operationIds.length, `operationIds are unique (${operationIds.join(', ')})`);

// API.md's endpoints.
const endpoints = [
  ['post', '/v1/jobs'], ['get', '/v1/jobs'], ['get', '/v1/jobs/{id}'], ['delete', '/v1/jobs/{id}'],
  ['get', '/v1/jobs/{id}/events'], ['get', '/v1/jobs/{id}/metrics'], ['get', '/v1/jobs/{id}/result'],
  ['get', '/healthz'], ['get', '/readyz'], ['get', '/metrics'], ['get', '/v1/info'], ['get', '/openapi.yaml'],
  ['get', '/v1/schemas/{name}'], ['get', '/'],
];
for (const [method, path] of endpoints) check(doc.paths?.[path]?.[method] !== undefined, `${method.toUpperCase()} ${path} is documented`);

console.log(`openapi.yaml: ${refs} $refs, ${compiled} schemas, ${Object.keys(doc.paths ?? {}).length} paths`);
finish();
