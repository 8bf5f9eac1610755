#!/usr/bin/env node
// What can be checked of docker/ without a Docker engine (CTest lint.docker, through
// scripts/lint-docker). Static checks of docker/Dockerfile and docker/compose.yaml against the
// repository, and, given the built binary, checks of the runtime stage against what that
// binary links and of the image's settings against the server that reads them:
// - stages: every base image is Debian bookworm, a `build` stage, a runtime stage last;
// - runtime stage: a non-root USER, HEALTHCHECK on /healthz with curl installed, EXPOSE 8080,
//   host 0.0.0.0, ENTRYPOINT `subflow serve` in exec form;
// - apt: every package exists in bookworm (when apt's lists are there), installs use
//   --no-install-recommends and drop the lists; the build stage installs exactly scripts/setup's
//   build packages (setup's test-only ones aside); the runtime stage no -dev package;
// - COPY: sources exist and are not .dockerignore'd; --from names an earlier stage; the build
//   stage has every folder the top-level CMakeLists.txt builds with tests and benchmarks off;
// - compose.yaml: parses, builds docker/Dockerfile from the repository root, publishes 8080,
//   has a health check on /healthz, sets only settings the server knows;
// - with BINARY: its direct shared libraries come from packages the runtime stage installs (or
//   debian:bookworm-slim has), and the server starts with the image's and compose's settings
//   and passes the image's own HEALTHCHECK command.
//
//   node scripts/lint-docker.mjs [BUILD/subflow]

import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, readdirSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { basename, dirname, join, normalize, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import YAML from 'yaml';
import { createChecks } from './checks.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const binary = process.argv[2] && resolve(process.argv[2]);

const { check, finish } = createChecks();
const note = (message) => console.log(`note ${message}`);
const read = (path) => readFileSync(join(root, path), 'utf8');
const run = (cmd, args, options = {}) => spawnSync(cmd, args, { encoding: 'utf8', ...options });

// --- Dockerfile --------------------------------------------------------------------------

/// Instructions {op, args, line} of a Dockerfile: comment lines dropped, `\` continuations joined.
function parseDockerfile(text) {
  const out = [];
  let current = null;
  text.split('\n').forEach((raw, i) => {
    const line = raw.trimEnd();
    if (/^\s*#/.test(line) || (!current && line.trim() === '')) return;
    const continued = line.endsWith('\\');
    const body = continued ? line.slice(0, -1) : line;
    if (current) current.args += ` ${body.trim()}`;
    else {
      const m = /^\s*(\S+)\s*(.*)$/.exec(body);
      current = { op: m[1].toUpperCase(), args: m[2], line: i + 1 };
    }
    if (!continued) {
      out.push(current);
      current = null;
    }
  });
  if (current) out.push(current);
  return out;
}

const dockerfile = parseDockerfile(read('docker/Dockerfile'));
const known = ['FROM', 'RUN', 'CMD', 'LABEL', 'EXPOSE', 'ENV', 'ADD', 'COPY', 'ENTRYPOINT', 'VOLUME', 'USER', 'WORKDIR', 'ARG',
  'ONBUILD', 'STOPSIGNAL', 'HEALTHCHECK', 'SHELL'];
const unknown = dockerfile.filter((i) => !known.includes(i.op));
check(dockerfile.length > 0 && unknown.length === 0,
  `Dockerfile: ${dockerfile.length} instructions${unknown.map((i) => `; line ${i.line}: unknown ${i.op}`).join('')}`);

const stages = [];
for (const ins of dockerfile) {
  if (ins.op === 'FROM') {
    const m = /^(?:--platform=\S+\s+)?(\S+)(?:\s+AS\s+(\S+))?\s*$/i.exec(ins.args);
    stages.push({ image: m?.[1] ?? ins.args, name: m?.[2], line: ins.line, ins: [] });
  } else if (stages.length) stages.at(-1).ins.push(ins);
  else check(ins.op === 'ARG', `Dockerfile:${ins.line}: only ARG may come before the first FROM`);
}
const stageNames = stages.map((s) => s.name).filter(Boolean);
check(stages.length >= 2, `multi-stage: ${stages.map((s) => `${s.image} AS ${s.name ?? '-'}`).join(', ')}`);
for (const s of stages)
  check(/:(.*-)?bookworm(-|$)/.test(s.image) || stageNames.includes(s.image), `Dockerfile:${s.line}: ${s.image} is a Debian bookworm image`);
const build = stages.find((s) => s.name === 'build');
const runtime = stages.at(-1);
check(build && /^debian:bookworm/.test(build.image), 'a stage `build` FROM debian:bookworm');
check(runtime && runtime !== build && /^debian:bookworm(-slim)?$/.test(runtime.image), `runtime stage last, FROM debian:bookworm-slim (${runtime?.image})`);

const of = (stage, op) => (stage?.ins ?? []).filter((i) => i.op === op);
const envOf = (stage) => {
  const env = {};
  for (const e of of(stage, 'ENV')) for (const m of e.args.matchAll(/([A-Za-z_][A-Za-z0-9_]*)=("[^"]*"|\S+)/g)) env[m[1]] = m[2].replace(/^"|"$/g, '');
  return env;
};
const runtimeEnv = envOf(runtime);

// Runtime stage: who, what, where.
const users = of(runtime, 'USER').map((u) => u.args.trim());
check(users.length > 0 && !/^(root|0)(:|$)/.test(users.at(-1)), `runtime stage runs as a non-root USER (${users.at(-1) ?? 'none'})`);
const health = of(runtime, 'HEALTHCHECK');
check(health.length === 1 && /\bCMD\b.*\/healthz\b/.test(health[0].args), 'runtime stage has one HEALTHCHECK probing /healthz');
check(of(runtime, 'EXPOSE').some((e) => /(^|\s)8080(\/tcp)?(\s|$)/.test(e.args)), 'runtime stage EXPOSEs 8080');
let entrypoint = null;
try {
  entrypoint = JSON.parse(of(runtime, 'ENTRYPOINT').at(-1)?.args ?? 'null');
} catch { /* reported below */ }
check(Array.isArray(entrypoint) && /\/subflow$/.test(entrypoint[0]) && entrypoint[1] === 'serve',
  `ENTRYPOINT is exec-form ["…/subflow", "serve", …] (${JSON.stringify(entrypoint)})`);
check(runtimeEnv.SUBFLOW_HOST === '0.0.0.0' || (entrypoint ?? []).join(' ').includes('--host 0.0.0.0'), 'listens on 0.0.0.0');
check((runtimeEnv.SUBFLOW_PORT ?? '8080') === '8080', `listens on port 8080 (SUBFLOW_PORT=${runtimeEnv.SUBFLOW_PORT ?? 'default'})`);
check(of(runtime, 'COPY').some((c) => entrypoint && c.args.trim().split(/\s+/).at(-1) === entrypoint[0]), `the runtime stage COPYs ${entrypoint?.[0]}`);

// apt-get install lists, per stage.
const aptPackages = (stage) => of(stage, 'RUN').flatMap((r) =>
  [...r.args.matchAll(/apt-get\s+install\s+([^&;|]*)/g)].flatMap((m) => m[1].trim().split(/\s+/).filter((t) => t && !t.startsWith('-'))));
for (const s of stages)
  for (const r of of(s, 'RUN').filter((r) => /apt-get\s+install/.test(r.args))) {
    check(/--no-install-recommends/.test(r.args), `Dockerfile:${r.line}: apt-get install --no-install-recommends`);
    check(/apt-get update/.test(r.args) && /rm -rf \/var\/lib\/apt\/lists/.test(r.args), `Dockerfile:${r.line}: apt-get update and removal of the lists in the same RUN`);
  }
const buildPackages = aptPackages(build);
const runtimePackages = aptPackages(runtime);
check(buildPackages.some((p) => p.endsWith('-dev')), `build stage installs -dev packages (${buildPackages.join(' ')})`);
const runtimeDev = runtimePackages.filter((p) => p.endsWith('-dev') || ['build-essential', 'cmake', 'gcc', 'g++', 'ninja-build'].includes(p));
check(runtimeDev.length === 0, `runtime stage installs runtime packages only (${runtimePackages.join(' ')})`);
check(runtimePackages.includes('curl'), 'curl, which the HEALTHCHECK runs, is in the runtime stage');

// scripts/setup is the one list of what building Subflow needs.
const setupList = (/debian_packages=\(([\s\S]*?)\n\)/.exec(read('scripts/setup'))?.[1] ?? '')
  .split('\n').map((l) => l.replace(/#.*/, '')).join(' ').split(/\s+/).filter(Boolean);
const testOnly = ['libgtest-dev', 'libgmock-dev', 'libbenchmark-dev', 'libosd-dev', 'libclang-rt-14-dev'];  // with tests and benchmarks off; clang's sanitizer and fuzzer runtimes
check(setupList.length > 0, `scripts/setup lists ${setupList.length} Debian packages`);
for (const p of buildPackages) check(setupList.includes(p), `build stage package ${p} is in scripts/setup`);
for (const p of setupList.filter((p) => p.endsWith('-dev') && !testOnly.includes(p)))
  check(buildPackages.includes(p), `scripts/setup's ${p} is in the build stage`);

// Do the names exist in bookworm? Only answerable from this machine's apt lists on bookworm.
const osRelease = existsSync('/etc/os-release') ? readFileSync('/etc/os-release', 'utf8') : '';
const haveLists = existsSync('/var/lib/apt/lists') && readdirSync('/var/lib/apt/lists').some((f) => f.includes('_Packages'));
const aptNames = [...new Set([...buildPackages, ...runtimePackages])];
if (/VERSION_CODENAME=bookworm/.test(osRelease) && haveLists) {
  const policy = run('apt-cache', ['policy', ...aptNames]).stdout ?? '';
  for (const p of aptNames) {
    const block = new RegExp(`^${p.replace(/[.+]/g, '\\$&')}:\\n\\s+Installed: .*\\n\\s+Candidate: (.*)$`, 'm').exec(policy);
    check(block && block[1] !== '(none)', `apt package ${p} exists in bookworm (${block?.[1] ?? 'unknown'})`);
  }
} else {
  note('not checking that the apt packages exist: no bookworm apt lists here (apt-get update on bookworm)');
}

// COPY sources.
const ignore = read('docker/Dockerfile.dockerignore').split('\n').map((l) => l.trim()).filter((l) => l && !l.startsWith('#'));
const ignoreRegexes = ignore.map((p) => new RegExp(`^${p.replace(/\/$/, '').replace(/[.+^$()|[\]{}]/g, '\\$&')
  .replace(/\*\*\//g, '(.*/)?').replace(/\*/g, '[^/]*').replace(/\?/g, '[^/]')}(/.*)?$`));
for (const s of stages)
  for (const c of [...of(s, 'COPY'), ...of(s, 'ADD')]) {
    const words = c.args.trim().split(/\s+/);
    const from = words.find((w) => w.startsWith('--from='))?.slice('--from='.length);
    const sources = words.filter((w) => !w.startsWith('--')).slice(0, -1);
    if (from) {
      const earlier = stages.slice(0, stages.indexOf(s)).map((t) => t.name);
      check(earlier.includes(from), `Dockerfile:${c.line}: --from=${from} names an earlier stage`);
      continue;
    }
    for (const src of sources) {
      const path = src.replace(/\/$/, '');
      check(existsSync(join(root, path)), `Dockerfile:${c.line}: COPY source ${src} exists`);
      check(!ignoreRegexes.some((r) => r.test(path)), `Dockerfile:${c.line}: COPY source ${src} is not excluded by Dockerfile.dockerignore`);
    }
  }

// The build stage must hold every folder CMake builds (tests and benchmarks off).
// What lands where it stands in the tree (relative to WORKDIR): `COPY engine/ engine/`,
// `COPY CMakeLists.txt ./`; a folder copied elsewhere would not be found by CMake.
const copied = of(build, 'COPY').filter((c) => !c.args.includes('--from=')).flatMap((c) => {
  const words = c.args.trim().split(/\s+/).filter((w) => !w.startsWith('--'));
  const dest = words.at(-1);
  return words.slice(0, -1).filter((src) => {
    const file = !src.endsWith('/') && existsSync(join(root, src)) && statSync(join(root, src)).isFile();
    const landing = file && dest.endsWith('/') ? `${dest}${basename(src)}` : dest;
    return normalize(landing).replace(/\/$/, '') === normalize(src).replace(/\/$/, '');
  }).map((src) => src.replace(/\/$/, ''));
});
const cmakeLine = of(build, 'RUN').map((r) => r.args).join(' ');
const conditions = [];
for (const line of read('CMakeLists.txt').split('\n')) {
  const code = line.replace(/#.*/, '');
  const open = /^\s*if\s*\((.*)\)/.exec(code);
  if (open) conditions.push(open[1].trim());
  if (/^\s*endif\s*\(/.test(code)) conditions.pop();
  const sub = /^\s*add_subdirectory\s*\(\s*(\S+)\s*\)/.exec(code);
  if (!sub) continue;
  const off = conditions.find((c) => new RegExp(`-D${c}=OFF\\b`).test(cmakeLine));
  check(copied.includes(sub[1]) || off, `build stage has ${sub[1]}/ (add_subdirectory${conditions.length ? ` under ${conditions.join(', ')}` : ''})${off ? `: off by -D${off}=OFF` : ''}`);
}
check(copied.includes('CMakeLists.txt'), 'build stage has CMakeLists.txt');

// The web front-end, when the tree has one: built in a stage, served from where SUBFLOW_WEB_ROOT says.
if (existsSync(join(root, 'web/package.json'))) {
  const web = stages.find((s) => of(s, 'RUN').some((r) => /npm run build/.test(r.args)));
  check(web && of(web, 'RUN').some((r) => /npm ci\b/.test(r.args)), 'a stage builds web/ (npm ci, npm run build)');
  const served = of(runtime, 'COPY').find((c) => web && c.args.includes(`--from=${web.name}`));
  const dest = served?.args.trim().split(/\s+/).at(-1).replace(/\/$/, '');
  check(dest && runtimeEnv.SUBFLOW_WEB_ROOT === dest, `SUBFLOW_WEB_ROOT (${runtimeEnv.SUBFLOW_WEB_ROOT}) is where the web build is copied (${dest})`);
}

// --- compose.yaml ------------------------------------------------------------------------

const composeDoc = YAML.parseDocument(read('docker/compose.yaml'), { uniqueKeys: true, strict: true });
for (const e of [...composeDoc.errors, ...composeDoc.warnings]) check(false, `compose.yaml: ${e.message}`);
const compose = composeDoc.toJS() ?? {};
const services = Object.entries(compose.services ?? {});
check(services.length === 1, `compose.yaml has one service (${services.map(([n]) => n).join(', ')})`);
const [, service = {}] = services[0] ?? [];
const context = resolve(root, 'docker', service.build?.context ?? '.');
check(context === root, `compose build context is the repository root (${service.build?.context})`);
check(service.build?.dockerfile && resolve(context, service.build.dockerfile) === join(root, 'docker/Dockerfile'),
  `compose builds docker/Dockerfile (${service.build?.dockerfile})`);
check((service.ports ?? []).some((p) => /(^|:)8080(\/tcp)?$/.test(String(p.target ?? p))), 'compose publishes container port 8080');
const composeHealth = [service.healthcheck?.test ?? []].flat().join(' ');
check(/\/healthz\b/.test(composeHealth), 'compose health check probes /healthz');
const composeEnv = Array.isArray(service.environment)
  ? Object.fromEntries(service.environment.map((e) => e.split(/=(.*)/s).slice(0, 2)))
  : (service.environment ?? {});

// Every setting named must be one the server reads: SUBFLOW_<FLAG> of `subflow serve --help`.
const help = binary && existsSync(binary) ? run(binary, ['serve', '--help']).stdout : read('server/server_config.cpp');
const flags = new Set([...help.matchAll(/^\W*--([a-z][a-z-]*)/gm)].map((m) => `SUBFLOW_${m[1].toUpperCase().replaceAll('-', '_')}`));
check(flags.size >= 10, `${flags.size} server settings known (from ${binary && existsSync(binary) ? 'subflow serve --help' : 'server/server_config.cpp'})`);
for (const name of [...Object.keys(runtimeEnv), ...Object.keys(composeEnv)].filter((n) => n.startsWith('SUBFLOW_')))
  check(flags.has(name), `${name} is a server setting`);

// --- The binary --------------------------------------------------------------------------

const baseImage = ['libc6', 'libgcc-s1', 'libstdc++6'];  // always in debian:bookworm-slim

/// The Debian package holding a shared library file (usrmerge: /lib is /usr/lib).
function packageOf(path) {
  for (const p of [path, path.replace(/^\/lib/, '/usr/lib')]) {
    const r = run('dpkg', ['-S', p]);
    if (r.status === 0) return r.stdout.split(':')[0].trim();
  }
  return null;
}

async function checkBinary() {
  if (!binary || !existsSync(binary)) {
    note(`not checking a binary${binary ? ` (${binary} is missing)` : ''}: pass BUILD/subflow`);
    return;
  }
  const needed = [...run('readelf', ['-d', binary]).stdout.matchAll(/\(NEEDED\)\s+Shared library: \[(.+)\]/g)].map((m) => m[1]);
  const where = Object.fromEntries([...run('ldd', [binary]).stdout.matchAll(/^\s*(\S+) => (\S+)/gm)].map((m) => [m[1], m[2]]));
  check(needed.length > 0, `${binary} links ${needed.join(' ')}`);
  // GCC links the sanitizer runtimes as shared libraries, clang (scripts/build --sanitize)
  // statically; its ASan runtime then exports __asan_init.
  const asanStatic = /\s__asan_init$/m.test(run('readelf', ['--dyn-syms', '-W', binary]).stdout);
  if (asanStatic || needed.some((lib) => /^lib(asan|ubsan|tsan)\./.test(lib))) {
    // scripts/test --sanitize: its libraries are not the image's (a Release build); only the
    // server settings are checked.
    note(`${binary} is a sanitizer build: its libraries are not compared with the runtime stage`);
    await checkServerStarts();
    return;
  }
  for (const lib of needed) {
    const pkg = where[lib] && where[lib] !== 'not' ? packageOf(where[lib]) : null;
    check(pkg && (runtimePackages.includes(pkg) || baseImage.includes(pkg)),
      `${lib} (package ${pkg ?? 'not found'}) is installed by the runtime stage or in debian:bookworm-slim`);
  }
  await checkServerStarts();
}

/// The server with the image's ENV and compose's environment (but loopback and a free port):
/// it must start, and the image's HEALTHCHECK command must pass against it.
async function checkServerStarts() {
  const empty = mkdtempSync(join(tmpdir(), 'subflow-lint-docker-'));
  const webDist = join(root, 'web/dist');
  const env = { ...process.env, ...runtimeEnv, ...composeEnv, SUBFLOW_HOST: '127.0.0.1', SUBFLOW_PORT: '0',
    SUBFLOW_WEB_ROOT: existsSync(webDist) && statSync(webDist).isDirectory() ? webDist : empty };
  const server = spawn(binary, entrypoint.slice(1), { env, stdio: ['ignore', 'pipe', 'pipe'] });
  const exited = new Promise((done) => server.on('exit', (code, signal) => done(code ?? signal)));
  let output = '';
  const port = await new Promise((done) => {
    const timer = setTimeout(() => done(null), 10000);
    const scan = (chunk) => {
      output += chunk;
      const m = /listening on http:\/\/127\.0\.0\.1:(\d+)/.exec(output);
      if (m) {
        clearTimeout(timer);
        done(m[1]);
      }
    };
    server.stdout.on('data', scan);
    server.stderr.on('data', scan);
    exited.then(() => done(null));
  });
  if (check(port !== null, `subflow serve starts with the image's settings${port ? ` (port ${port})` : `:\n${output}`}`)) {
    const probe = health[0].args.replace(/^.*?\bCMD\s+/, '');
    const r = run('sh', ['-c', probe], { env: { ...process.env, SUBFLOW_PORT: port }, timeout: 5000 });
    check(r.status === 0, `the HEALTHCHECK command passes (${probe})${r.status === 0 ? '' : `: ${r.stderr}`}`);
  }
  server.kill('SIGTERM');
  let timer;
  const code = await Promise.race([exited, new Promise((done) => { timer = setTimeout(() => done('still running'), 15000); })]);
  clearTimeout(timer);
  if (code === 'still running') server.kill('SIGKILL');
  if (port !== null) check(code === 0, `SIGTERM stops it with exit 0 (${code})`);
  rmSync(empty, { recursive: true, force: true });
}

await checkBinary();
finish();
