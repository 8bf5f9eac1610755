#!/usr/bin/env node
// End-to-end test of the web front-end in headless Chromium (Debian's chromium, driven by npm
// playwright-core from web/node_modules): the real `subflow serve` serves web/dist, and the
// test uses the page as a newcomer would.
//  1. An API error is shown next to its field (time_step = -1 -> 400 at /flow/time_step).
//  2. A small example job (catenoid, mean curvature flow): the plot receives points, the state
//     reaches `succeeded`, the 3D canvas is not blank (pixels of a screenshot), and the glb of
//     the page's download button passes the Khronos glTF-Validator.
//  3. The same job opened by URL (?job=ID, as scripts/demo prints it) replays its history.
//  4. A long Willmore job is cancelled from the page.
//  5. A Willmore example (spherical-cap) to the end; `--screenshot FILE` saves the page then.
//  6. An uploaded OBJ: its boundary loop is found, tilted co-normals bend it (Willmore).
//  7. Another origin with an API key: the page of server 1 drives server 2 (--api-key,
//     --cors-origins), its event stream read through fetch since EventSource sends no header.
//
//   node tests/web/e2e.mjs BUILD/subflow [--web-root web/dist] [--out DIR] [--screenshot PNG]
// Environment: CHROMIUM (default /usr/bin/chromium). Exit 0 when every check passed.
import { spawn, execFile } from 'node:child_process';
import { mkdir, readFile, writeFile } from 'node:fs/promises';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const args = parseArgs(process.argv.slice(2));
const DEADLINE_MS = 60_000;
const started = Date.now();
// playwright-core is installed with the front-end (web/package.json), not beside this file.
const { chromium } = createRequire(join(root, 'web/package.json'))('playwright-core');

const servers = [];
let browser;
const timer = setTimeout(() => fail(`took more than ${DEADLINE_MS / 1000} s`), DEADLINE_MS);

try {
  await mkdir(args.out, { recursive: true });
  const main = await startServer([]);
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    // As root in a container: no sandbox. WebGL without a GPU: ANGLE on SwiftShader, which
    // recent Chromium only enables on request. The rest keeps Chromium off the network.
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'],
  });
  const context = await browser.newContext({ viewport: { width: 1440, height: 900 }, acceptDownloads: true });
  const page = await newPage(context);

  await step('page loads with the schema form', async () => {
    await page.goto(`${main.url}/?example=catenoid`);
    await page.locator('#submit:enabled').waitFor({ timeout: 10_000 });
    expect(await page.inputValue('[name="/flow/type"]') === 'mean_curvature', 'the catenoid example sets mean_curvature');
    expect(await page.inputValue('[name="/flow/tolerance"]') === '1e-7', 'the example\'s tolerance is shown');
  });

  await step('an API error is shown next to its field', async () => {
    await page.fill('[name="/flow/time_step"]', '-1');
    await page.click('#submit');
    const error = page.locator('[data-field="/flow/time_step"] .field-error');
    await error.waitFor({ timeout: 5_000 });
    const text = await error.textContent();
    expect(/time_step/.test(text) || /greater|positive|> ?0|exclusive/i.test(text), `message names the problem: ${text}`);
    expect(await page.getAttribute('#job-state', 'data-state') === 'idle', 'no job was started');
    console.log(`    shown: "${text}"`);
    await page.fill('[name="/flow/time_step"]', '1');
  });

  let catenoidId;
  await step('catenoid job: plot, state, 3D view, glb download', async () => {
    await runJob(page, 'succeeded', 20_000);
    const points = Number(await page.getAttribute('#plot', 'data-points'));
    expect(points >= 10, `the plot received ${points} points`);
    await page.locator('#view-caption', { hasText: 'Limit surface' }).waitFor({ timeout: 10_000 });
    catenoidId = new URL(page.url()).searchParams.get('job');
    expect(/^[0-9a-f]{32}$/.test(catenoidId ?? ''), `the page URL names the job: ${page.url()}`);
    await expectNotBlank(page, 'catenoid');
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-glb')]);
    const file = join(args.out, 'catenoid.glb');
    await download.saveAs(file);
    await checkGlb(file);
  });

  await step('the finished job opened by URL replays its history', async () => {
    const again = await newPage(context);
    await again.goto(`${main.url}/?job=${catenoidId}`);
    await again.locator('#job-state[data-state="succeeded"]').waitFor({ timeout: 10_000 });
    await again.locator('#view-caption', { hasText: 'Limit surface' }).waitFor({ timeout: 10_000 });
    const points = Number(await again.getAttribute('#plot', 'data-points'));
    expect(points >= 10, `replayed ${points} points`);
    expect(await again.inputValue('#mesh-source') === 'catenoid', 'the form shows the job\'s example');
    await again.close();
  });

  await step('a running Willmore job is cancelled', async () => {
    await page.selectOption('#mesh-source', 'spherical-cap');
    await page.waitForFunction(() => document.querySelector('[name="/flow/type"]').value === 'willmore');
    await page.fill('[name="/flow/max_steps"]', '100000');
    await page.fill('[name="/flow/tolerance"]', '1e-300');
    await runJob(page, 'running', 15_000);
    await page.waitForFunction(() => Number(document.querySelector('#plot').dataset.points) >= 3, null, { timeout: 15_000 });
    await page.click('#cancel');
    await page.locator('#job-state[data-state="cancelled"]').waitFor({ timeout: 10_000 });
    expect(await page.isDisabled('#cancel'), 'cancel is disabled once the job is cancelled');
  });

  await step('spherical-cap Willmore job to the end', async () => {
    await page.selectOption('#mesh-source', 'catenoid');  // reload the example's own settings
    await page.selectOption('#mesh-source', 'spherical-cap');
    await page.waitForFunction(() => document.querySelector('[name="/flow/max_steps"]').value === '100');  // the example's own
    await runJob(page, 'succeeded', 30_000);
    await page.locator('#view-caption', { hasText: 'Limit surface' }).waitFor({ timeout: 10_000 });
    // The summary gets the final figures once the result is loaded (slow under sanitizers).
    await page.waitForFunction(() => /∫H² dA [0-9.]+/.test(document.querySelector('#job-summary').textContent), null,
                               { timeout: 15_000 });
    const summary = await page.textContent('#job-summary');
    const energy = Number(/∫H² dA ([0-9.]+)/.exec(summary)?.[1]);
    // 145 vertices: W is 4.7% below the cap's (the boundary strip; it falls under refinement,
    // engine test WillmoreFlow.TiltedConormalsMakeASphericalCap).
    expect(Math.abs(energy - 0.8418) < 0.05, `∫H² dA of the cap is ${energy} (exact 0.841787): ${summary}`);
    await expectNotBlank(page, 'spherical-cap');
    if (args.screenshot) {
      await page.mouse.move(0, 0);
      await mkdir(dirname(args.screenshot), { recursive: true });
      await page.screenshot({ path: args.screenshot });
      console.log(`    saved ${args.screenshot}`);
    }
    await page.check('#show-curvature');
    await expectNotBlank(page, 'spherical-cap, mean curvature colours');
  });

  await step('an uploaded OBJ: its boundary loop, tilted co-normals, a Willmore run', async () => {
    const file = join(args.out, 'sheet.obj');
    await writeFile(file, sheetObj(4));
    await page.setInputFiles('#obj-file', file);
    await page.locator('#curves-panel', { hasText: 'Boundary loop 1 · 16 vertices' }).waitFor({ timeout: 5_000 });
    await page.selectOption('#curves-panel select', 'tilt');
    await page.fill('#curves-panel input[type=number]', '20');
    await page.selectOption('[name="/flow/type"]', 'willmore');
    await page.fill('[name="/flow/time_step"]', '0.002');
    await page.fill('[name="/flow/max_steps"]', '20');
    await runJob(page, 'succeeded', 20_000);
    await page.locator('#view-caption', { hasText: 'Limit surface of sheet' }).waitFor({ timeout: 10_000 });
    const summary = await page.textContent('#job-summary');
    const energy = Number(/∫H² dA ([0-9.e+-]+)/.exec(summary)?.[1]);
    expect(energy > 0.01, `the tilted co-normals bent the flat sheet (∫H² dA ${energy}): ${summary}`);
    await expectNotBlank(page, 'uploaded sheet');
  });

  await step('another origin with an API key (CORS)', async () => {
    const secured = await startServer(['--api-key', 'e2e-secret', '--cors-origins', main.url]);
    const other = await newPage(context);
    await other.goto(`${main.url}/?api=${encodeURIComponent(secured.url)}&example=hybrid-saddle`);
    await other.locator('[data-field="connection/key"] .field-error').waitFor({ timeout: 10_000 });
    await other.fill('#api-key', 'e2e-secret');
    await other.click('#api-connect');
    await other.locator('#submit:enabled').waitFor({ timeout: 10_000 });
    await runJob(other, 'succeeded', 15_000);
    await other.locator('#view-caption', { hasText: 'Limit surface' }).waitFor({ timeout: 10_000 });
    await other.close();
  });

  console.log(`e2e: all checks passed in ${((Date.now() - started) / 1000).toFixed(1)} s`);
  await shutdown(0);
} catch (error) {
  fail(error.stack ?? String(error));
}

// --- helpers ------------------------------------------------------------------------------

function parseArgs(argv) {
  const out = { binary: argv[0], webRoot: join(root, 'web/dist'), out: join(root, 'build/test-output/web-e2e'), screenshot: '' };
  for (let i = 1; i < argv.length; i += 2) {
    const key = { '--web-root': 'webRoot', '--out': 'out', '--screenshot': 'screenshot' }[argv[i]];
    if (!key || argv[i + 1] === undefined) usage();
    out[key] = resolve(argv[i + 1]);
  }
  if (!out.binary) usage();
  return out;
}

function usage() {
  console.error('usage: node tests/web/e2e.mjs SUBFLOW_BINARY [--web-root DIR] [--out DIR] [--screenshot FILE.png]');
  process.exit(2);
}

/** `subflow serve --port 0` with the front-end; resolves when it logged its port. */
function startServer(extra) {
  return new Promise((resolveStart, rejectStart) => {
    const child = spawn(args.binary, ['serve', '--host', '127.0.0.1', '--port', '0', '--web-root', args.webRoot,
      '--shutdown-grace', '1s', ...extra], { stdio: ['ignore', 'pipe', 'pipe'] });
    const server = { child, log: '' };
    servers.push(server);
    const onData = (chunk) => {
      server.log += chunk;
      const port = /listening on http:\/\/127\.0\.0\.1:(\d+)/.exec(server.log)?.[1];
      if (port && !server.url) {
        server.url = `http://127.0.0.1:${port}`;
        if (/front-end not built/.test(server.log)) rejectStart(new Error(`no built front-end at ${args.webRoot}: run npm run build in web/`));
        else resolveStart(server);
      }
    };
    child.stdout.on('data', onData);
    child.stderr.on('data', onData);
    child.on('exit', (code) => { if (!server.url) rejectStart(new Error(`subflow serve exited ${code}:\n${server.log}`)); });
  });
}

async function newPage(context) {
  const page = await context.newPage();
  page.on('pageerror', (e) => fail(`page error: ${e.stack ?? e}`));
  page.on('console', (m) => { if (m.type() === 'error' && !/status of 40[01]/.test(m.text())) console.log(`    console: ${m.text()}`); });
  return page;
}

async function step(name, body) {
  const t = Date.now();
  await body();
  console.log(`ok   ${name} (${((Date.now() - t) / 1000).toFixed(1)} s)`);
}

function expect(condition, message) {
  if (!condition) throw new Error(`check failed: ${message}`);
}

/**
 * Submits the form and waits until the new job (the page URL's ?job= changes) reaches `state`;
 * a final state other than the one expected fails at once, with what the page shows.
 */
async function runJob(page, state, timeout) {
  const before = new URL(page.url()).searchParams.get('job');
  await page.click('#submit');
  await page.waitForFunction((old) => new URLSearchParams(window.location.search).get('job') !== old, before, { timeout: 10_000 })
    .catch(async () => { throw new Error(`no job was started; the page says: ${await page.textContent('#job-form')}`); });
  const reached = await page.waitForFunction((want) => {
    const s = document.querySelector('#job-state').dataset.state;
    return (s === want || ['succeeded', 'failed', 'cancelled'].includes(s)) && s;
  }, state, { timeout }).then((h) => h.jsonValue());
  if (reached !== state) {
    throw new Error(`the job ended ${reached}, not ${state}: ${await page.textContent('#job-summary')} ${await page.textContent('#form-error')}`);
  }
}

/**
 * A screenshot of the 3D view, decoded by the browser itself (no PNG library needed): at least
 * 5 % of its pixels must differ clearly from the view's background colour #eef0f3.
 */
async function expectNotBlank(page, what) {
  await page.waitForTimeout(300);  // the ResizeObserver/redraw of the last change
  // Only the WebGL drawing counts: the caption and legend over it are hidden for the shot.
  const png = await page.locator('#viewport canvas').screenshot({ style: '.view-caption, .view-legend { visibility: hidden; }' });
  const share = await page.evaluate(async (base64) => {
    const image = new Image();
    image.src = `data:image/png;base64,${base64}`;
    await image.decode();
    const canvas = Object.assign(document.createElement('canvas'), { width: image.width, height: image.height });
    const g = canvas.getContext('2d');
    g.drawImage(image, 0, 0);
    const { data } = g.getImageData(0, 0, image.width, image.height);
    let differ = 0;
    for (let i = 0; i < data.length; i += 4) {
      if (Math.abs(data[i] - 0xee) + Math.abs(data[i + 1] - 0xf0) + Math.abs(data[i + 2] - 0xf3) > 30) ++differ;
    }
    return differ / (data.length / 4);
  }, png.toString('base64'));
  await writeFile(join(args.out, `${what.replace(/[^\w]+/g, '-')}.png`), png);
  console.log(`    ${what}: ${(100 * share).toFixed(1)} % of the 3D view's pixels are drawn`);
  expect(share > 0.05, `the 3D view of ${what} is blank (${(100 * share).toFixed(2)} % drawn)`);
}

/** The downloaded glb: the Khronos validator finds no errors; both patch kinds and H are there. */
async function checkGlb(file) {
  const bytes = await readFile(file);
  expect(bytes.readUInt32LE(0) === 0x46546c67, 'the download is a glb (magic glTF)');
  const doc = JSON.parse(bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8'));
  const primitives = doc.meshes[0].primitives;
  expect(primitives.length === 2, `triangle and quad patches are two primitives (${primitives.length})`);
  expect(primitives.every((p) => '_MEAN_CURVATURE' in p.attributes), 'every primitive has _MEAN_CURVATURE');
  const validator = join(root, 'scripts/validate-gltf.mjs');
  const output = await new Promise((done) => execFile('node', [validator, file], (error, stdout, stderr) => done({ error, text: stdout + stderr })));
  console.log(`    ${output.text.trim().split('\n')[0]}`);
  expect(!output.error, `glTF-Validator: ${output.text}`);
}

/** A flat n × n sheet in the unit square, quads on the left half, triangles on the right. */
function sheetObj(n) {
  const lines = ['# flat hybrid sheet (tests/web/e2e.mjs)'];
  for (let j = 0; j <= n; ++j) for (let i = 0; i <= n; ++i) lines.push(`v ${i / n - 0.5} ${j / n - 0.5} 0`);
  const v = (i, j) => j * (n + 1) + i + 1;
  for (let j = 0; j < n; ++j) {
    for (let i = 0; i < n; ++i) {
      if (2 * i < n) lines.push(`f ${v(i, j)} ${v(i + 1, j)} ${v(i + 1, j + 1)} ${v(i, j + 1)}`);
      else lines.push(`f ${v(i, j)} ${v(i + 1, j)} ${v(i + 1, j + 1)}`, `f ${v(i, j)} ${v(i + 1, j + 1)} ${v(i, j + 1)}`);
    }
  }
  return `${lines.join('\n')}\n`;
}

async function shutdown(code) {
  clearTimeout(timer);
  await browser?.close().catch(() => {});
  for (const s of servers) s.child.kill('SIGTERM');
  process.exit(code);
}

function fail(message) {
  console.error(`e2e: FAIL: ${message}`);
  for (const s of servers) console.error(`--- server log (last lines)\n${s.log.split('\n').slice(-15).join('\n')}`);
  shutdown(1);
}
