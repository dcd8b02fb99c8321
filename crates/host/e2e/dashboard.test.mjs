// End-to-end test of the hydrohil dashboard in headless Debian Chromium (playwright-core).
//
//   node dashboard.test.mjs                      # starts its own target (HYDROHIL_BIN, else
//                                                # ../../../target/debug/hydrohil)
//   HYDROHIL_URL=http://127.0.0.1:8080 HYDROHIL_TOKEN=… node dashboard.test.mjs   # a running target
//
// Checks: the page refuses a browser without the token and loads from the printed token URL
// (which it then removes from the address bar), with its six scopes whose y tick labels are
// distinct (the precision the span needs), the scopes show moving signals (values change
// over time), a parameter set in the page takes effect (read back through the API, and a new
// θ1 target moves the arm there), a bad value shows the API's validation message, and the
// Stop / Start / Reset and Record buttons work (the recording lands in the recordings
// directory and is offered for download); a fault added in the Faults panel is listed with
// its id (the API's list and status agree), a bad one shows the API's message, Clear
// removes it.
// Writes a screenshot to $SCREENSHOT (default dashboard.png here). Exits non-zero on failure.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import path from 'node:path';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../../..');
const failures = [];
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const work = fs.mkdtempSync(path.join(process.env.TMPDIR || '/tmp', 'hydrohil-e2e-'));
const dataDir = path.join(work, 'recordings');

async function startTarget() {
  if (process.env.HYDROHIL_URL) {
    const url = process.env.HYDROHIL_URL;
    return { url, token: process.env.HYDROHIL_TOKEN, dashboard: `${url}/?token=${process.env.HYDROHIL_TOKEN}`, proc: null };
  }
  const bin = process.env.HYDROHIL_BIN || path.join(root, 'target/debug/hydrohil');
  const proc = spawn(bin, ['serve', 'scenarios/fig9-hil.toml', '--set', 'io.backend=loopback', '--api', '127.0.0.1:0', '--start', '--data-dir', dataDir],
    { cwd: root, stdio: ['ignore', 'ignore', 'pipe'], env: { ...process.env, HYDROHIL_RUNTIME_DIR: path.join(work, 'rt') } });
  // The printed dashboard URL carries the token, as a user would copy it.
  const dashboard = await new Promise((resolve, reject) => {
    let buf = '';
    const t = setTimeout(() => reject(new Error('the target did not print its dashboard URL within 60 s:\n' + buf)), 60000);
    proc.stderr.on('data', (d) => {
      buf += d;
      const m = buf.match(/dashboard: (http:\/\/\S+\?token=\S+)/);
      if (m) { clearTimeout(t); resolve(m[1]); }
    });
    proc.on('exit', (c) => reject(new Error(`the target exited (${c}):\n${buf}`)));
  });
  const u = new URL(dashboard);
  return { url: u.origin, token: u.searchParams.get('token'), dashboard, proc };
}

const { url, token, dashboard, proc } = await startTarget();

async function api(url, method, p, body) {
  const headers = { Authorization: `Bearer ${token}` };
  if (body) headers['Content-Type'] = 'application/json';
  const r = await fetch(url + p, { method, headers, body: body ? JSON.stringify(body) : undefined });
  return { status: r.status, json: await r.json() };
}

let browser;
try {
  console.log(`target ${url}`);
  const st = await api(url, 'GET', '/api/status');
  if (st.json.state !== 'running') await api(url, 'POST', '/api/start');
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  // Without the token a browser gets the API's 401, not the page.
  const stranger = await browser.newPage();
  const refused = await stranger.goto(url + '/');
  check(refused.status() === 401, `the page without the token: HTTP ${refused.status()}`);
  await stranger.close();
  const page = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  // Failed requests are logged by Chromium as console errors; the 400 of the bad value is expected.
  page.on('console', (m) => { if (m.type() === 'error' && !/Failed to load resource: the server responded with a status of (400|401)/.test(m.text())) errors.push(m.text()); });
  await page.goto(dashboard, { waitUntil: 'load' });
  check((await page.title()) === 'hydrohil target', 'page loads from the token URL (title)');
  check(!page.url().includes('token='), `the token is removed from the address bar (${page.url()})`);
  await page.waitForFunction(() => window.hydrohil && window.hydrohil.rows > 20, null, { timeout: 15000 });
  check((await page.locator('.uplot').count()) === 6, 'six uPlot scopes');
  const a = await page.evaluate(() => ({ rows: window.hydrohil.rows, ...window.hydrohil.last }));
  await sleep(2000);
  const b = await page.evaluate(() => ({ rows: window.hydrohil.rows, ...window.hydrohil.last }));
  check(b.rows > a.rows + 20, `rows keep arriving (${a.rows} → ${b.rows})`);
  check(b.t > a.t, `sim time advances in the scopes (${a.t} → ${b.t})`);
  const moved = ['theta1', 'xp', 'p1a', 'p3b', 'u1'].filter((s) => a[s] !== b[s]);
  check(moved.length >= 2, `signals change over time (${moved.join(', ')})`);
  // Every scope's y tick labels are distinct: as many decimals as the tick spacing needs
  // (xp in mm moves by tenths around 100 mm: "100.0, 100.1, …", not "0.1, 0.1, 0.1").
  const ticks = await page.evaluate(() => window.hydrohil.plots.map((p) => ({ title: p.root.querySelector('.u-title').textContent, labels: p.axes[1]._values })));
  for (const { title, labels } of ticks) {
    const ok = Array.isArray(labels) && labels.length >= 2 && new Set(labels).size === labels.length;
    check(ok, `${title}: y tick labels distinct (${labels && labels.join(', ')})`);
  }
  check(ticks.some((t) => t.title === 'xp [mm]'), 'the xp scope is in mm');
  // The axes' formatter on the spans of the bug report: tenths of a mm around 100 mm, and
  // the same in metres; uPlot's own default would print 0.1 three times.
  const fmt = await page.evaluate(() => [
    window.hydrohil.tickLabels(null, [99.9, 100.0, 100.1, 100.2], 1, 0, 0.1),
    window.hydrohil.tickLabels(null, [0.0999, 0.1, 0.1001], 1, 0, 0.0001),
    window.hydrohil.tickLabels(null, [-2e5, 0, 2e5], 1, 0, 2e5),
  ]);
  check(JSON.stringify(fmt) === JSON.stringify([['99.9', '100.0', '100.1', '100.2'], ['0.0999', '0.1000', '0.1001'], ['-200000', '0', '200000']]), `tick labels for narrow spans: ${JSON.stringify(fmt)}`);
  // The parameter table is there; a good value is accepted and read back through the API.
  await page.waitForSelector('input[name="supply.pressure"]');
  await page.fill('input[name="supply.pressure"]', '12000000');
  await page.press('input[name="supply.pressure"]', 'Enter');
  await page.waitForSelector('input[name="supply.pressure"].good', { timeout: 5000 });
  const ps = await api(url, 'GET', '/api/params/supply.pressure');
  check(ps.json.value === 12000000, `supply.pressure set in the page reads back 1.2e7 (${ps.json.value})`);
  // A bad value shows the API's message next to the field.
  await page.fill('input[name="cylinder.mass"]', '-5');
  await page.press('input[name="cylinder.mass"]', 'Enter');
  await page.waitForSelector('input[name="cylinder.mass"].bad', { timeout: 5000 });
  const errText = await page.locator('tr[data-name="cylinder.mass"] .err').textContent();
  check(/out of range/.test(errText) && /100000/.test(errText), `validation message shown: "${errText}"`);
  // A new θ1 target set in the page moves the arm there (seen in the scope data and the API).
  await page.fill('input[name="axis.theta1.move_time"]', '0.5');
  await page.press('input[name="axis.theta1.move_time"]', 'Enter');
  await page.waitForSelector('input[name="axis.theta1.move_time"].good', { timeout: 5000 });
  await page.fill('input[name="axis.theta1.target"]', '1.5');
  await page.press('input[name="axis.theta1.target"]', 'Enter');
  await page.waitForSelector('input[name="axis.theta1.target"].good', { timeout: 5000 });
  let reached = false;
  for (let i = 0; i < 50 && !reached; i++) {
    await sleep(200);
    const l = await page.evaluate(() => window.hydrohil.last);
    reached = Math.abs(l.theta1_ref - 1.5) < 1e-6 && Math.abs(l.theta1 - 1.5) < 0.05;
  }
  check(reached, 'θ1 target 1.5 rad set in the page: reference and θ1 reach it');
  // Faults panel: add one from the form, see it listed with its id, a bad one shows the
  // API's message naming the key, Clear removes it (read back through the API).
  await page.fill('#fault-form input[name="type"]', 'sensor_offset');
  await page.fill('#fault-form input[name="signal"]', 'theta2');
  await page.fill('#fault-form input[name="value"]', '0.02');
  await page.fill('#fault-form input[name="end"]', '100');
  await page.click('#fault-add');
  await page.waitForSelector('#fault-list tr.fault.active', { timeout: 10000 });
  const live = (await api(url, 'GET', '/api/faults')).json.faults.filter((f) => f.source === 'api');
  check(live.length === 1 && live[0].type === 'sensor_offset' && live[0].signal === 'theta2' && live[0].value === 0.02, `fault added from the page is in the API's list (${JSON.stringify(live)})`);
  const rowText = live.length ? await page.locator(`#fault-list tr[data-id="${live[0].id}"]`).textContent() : '';
  check(rowText.includes('#' + (live[0] && live[0].id)) && rowText.includes('sensor_offset:theta2'), `the panel lists it with its id: "${rowText}"`);
  const st2 = (await api(url, 'GET', '/api/status')).json;
  check(st2.faults.some((f) => live[0] && f.id === live[0].id), 'the status lists it as active');
  await page.fill('#fault-form input[name="signal"]', 'bogus');
  await page.click('#fault-add');
  await page.waitForFunction(() => document.getElementById('fault-err').textContent.length > 0, null, { timeout: 5000 });
  const ferr = await page.locator('#fault-err').textContent();
  check(/signal = "bogus"/.test(ferr) && /must be one of/.test(ferr), `bad fault: the API's message is shown: "${ferr}"`);
  if (live.length) await page.click(`#fault-list tr[data-id="${live[0].id}"] .fault-clear`);
  await page.waitForFunction(() => !document.querySelector('#fault-list tr.fault'), null, { timeout: 10000 });
  const left = (await api(url, 'GET', '/api/faults')).json.faults;
  check(left.length === 0, `Clear removes the fault (${left.length} left)`);
  await sleep(1500); // let the scopes show the move
  const shot = process.env.SCREENSHOT || path.join(here, 'dashboard.png');
  await page.screenshot({ path: shot, fullPage: true });
  console.log(`screenshot ${shot}`);
  // The buttons: Stop, Start, Reset, and a recording from the page.
  const state = async () => (await api(url, 'GET', '/api/status')).json;
  await page.click('#btn-stop');
  await page.waitForFunction(() => window.hydrohil.status && window.hydrohil.status.state === 'stopped', null, { timeout: 5000 });
  check((await state()).state === 'stopped', 'Stop button stops the target');
  await page.click('#btn-start');
  await page.waitForFunction(() => window.hydrohil.status && window.hydrohil.status.state === 'running', null, { timeout: 5000 });
  check((await state()).state === 'running', 'Start button starts it again');
  await sleep(500);
  await page.click('#btn-reset');
  await sleep(300);
  const afterReset = await state();
  check(afterReset.state === 'running' && afterReset.sim_time < 1.0, `Reset button: back to t ≈ 0 (${afterReset.sim_time} s), still running`);
  await page.fill('#rec-name', 'e2e.csv');
  await page.click('#rec-start');
  await page.waitForFunction(() => window.hydrohil.status && window.hydrohil.status.recording.active && window.hydrohil.status.recording.rows > 50, null, { timeout: 30000 });
  await page.click('#rec-stop');
  await page.waitForFunction(() => window.hydrohil.status && !window.hydrohil.status.recording.active, null, { timeout: 10000 });
  const r = (await api(url, 'GET', '/api/record')).json;
  const recFile = path.join(dataDir, 'e2e.csv');
  check(!r.active && r.name === 'e2e.csv' && r.rows > 50 && (proc === null || fs.readFileSync(recFile, 'utf8').startsWith('t,theta1_ref,theta1,')), `recording from the page: ${r.rows} rows in ${r.name}`);
  await page.waitForSelector('#rec-files a[download="e2e.csv"]', { timeout: 5000 });
  const dl = await page.evaluate(async () => (await fetch(document.querySelector('#rec-files a[download="e2e.csv"]').href)).text());
  check(dl.startsWith('t,theta1_ref,theta1,'), 'the recording downloads from the page (token cookie)');
  const s = await page.evaluate(() => window.hydrohil.status);
  check(s && s.state === 'running' && s.tet_max_ns > 0, `timing panel has status (state ${s && s.state}, TET max ${s && s.tet_max_ns} ns)`);
  check(errors.length === 0, `no page errors${errors.length ? ': ' + errors.join('; ') : ''}`);
} catch (e) {
  check(false, 'exception: ' + (e && e.stack ? e.stack : e));
} finally {
  if (browser) await browser.close();
  if (proc) proc.kill('SIGTERM');
  fs.rmSync(work, { recursive: true, force: true });
}
if (failures.length) {
  console.log(`${failures.length} check(s) failed`);
  process.exit(1);
}
console.log('dashboard e2e: all checks passed');
