// hydrohil dashboard: plain JS, no build step. Talks to the target's API (docs/api.yaml).
'use strict';
const $ = (id) => document.getElementById(id);
// Opened as /?token=…: the answer set the token cookie; take the token out of the address
// bar (and so out of the history and of screenshots).
if (new URLSearchParams(location.search).has('token')) history.replaceState(null, '', location.pathname);
const WINDOW_S = 10;              // seconds of history in the scopes
const RATE = 50;                  // rows per second requested
const SCOPES = [
  { title: 'θ1 [rad]', series: [['theta1_ref', 'θ1 ref', '#e53e3e', [6, 4]], ['theta1', 'θ1', '#2b6cb0']] },
  { title: 'xp [mm]', series: [['xp_ref', 'xp ref', '#e53e3e', [6, 4]], ['xp', 'xp', '#2b6cb0']], scale: 1e3 },
  { title: 'valve commands u1, u3 [-]', series: [['u1', 'u1', '#2b6cb0'], ['u3', 'u3', '#38a169']] },
  { title: 'ω1 [rad/s], vp [m/s]', series: [['omega1', 'ω1', '#2b6cb0'], ['vp', 'vp', '#38a169']] },
  { title: 'p1A, p1B [bar]', series: [['p1a', 'p1A', '#2b6cb0'], ['p1b', 'p1B', '#dd6b20']], scale: 1e-5 },
  { title: 'p3A, p3B [bar]', series: [['p3a', 'p3A', '#2b6cb0'], ['p3b', 'p3B', '#dd6b20']], scale: 1e-5 },
];
const SIGNALS = SCOPES.flatMap((s) => s.series.map((x) => x[0]));
// Exposed for tests and the curious: rows received, last values, frames/drops seen.
const hh = (window.hydrohil = { rows: 0, frames: 0, dropped: 0, last: {}, status: null, faults: [], plots: [], tickLabels: null });

function msg(text, bad) {
  const m = $('msg');
  m.textContent = text;
  m.style.color = bad ? '#ff9b9b' : '#ffd27a';
}

async function api(method, path, body) {
  const r = await fetch(path, {
    method,
    headers: body ? { 'Content-Type': 'application/json' } : {},
    body: body ? JSON.stringify(body) : undefined,
    credentials: 'same-origin',
  });
  let j = null;
  try { j = await r.json(); } catch (e) { j = { error: 'no JSON in the answer' }; }
  if (!r.ok) throw new Error((j && j.error) || ('HTTP ' + r.status));
  return j;
}

// ---- scopes ---------------------------------------------------------------------------
// Tick labels with as many decimals as the tick spacing needs (uPlot's default keeps at
// most three significant decimals, so 100.1, 100.2 mm in metres all read "0.1").
function decimals(incr) {
  if (!(incr > 0) || !Number.isFinite(incr)) return 0;
  let d = 0;
  while (d < 12 && Math.abs(Math.round(incr * 10 ** d) - incr * 10 ** d) > 1e-6 * incr * 10 ** d) d++;
  return d;
}
function tickLabels(u, splits, axisIdx, space, incr) {
  const d = decimals(incr);
  return splits.map((v) => (v == null ? '' : v.toFixed(d)));
}
hh.tickLabels = tickLabels;
const data = SCOPES.map((s) => [[], ...s.series.map(() => [])]);
function makeScopes() {
  const root = $('scopes');
  const width = Math.max(320, Math.floor((root.clientWidth - 16) / 2) - 10);
  SCOPES.forEach((s, i) => {
    const el = document.createElement('div');
    el.className = 'scope';
    el.dataset.scope = String(i);
    root.appendChild(el);
    const opts = {
      title: s.title, width, height: 210,
      scales: { x: { time: false } },
      series: [{ label: 't [s]', value: (u, v) => (v == null ? '–' : v.toFixed(2)) },
        ...s.series.map(([, label, stroke, dash]) => ({ label, stroke, width: 1.5, dash, value: (u, v) => (v == null ? '–' : v.toPrecision(4)) }))],
      axes: [{ label: 't [s]' }, { values: tickLabels, size: 60 }],
      legend: { live: true },
    };
    hh.plots.push(new uPlot(opts, data[i], el));
  });
}

function onRows(names, rows) {
  const idx = Object.fromEntries(names.map((n, i) => [n, i]));
  for (const r of rows) {
    const t = r[0];
    // A reset sends time back to 0: start the scopes over.
    const d0 = data[0][0];
    if (d0.length && t < d0[d0.length - 1]) data.forEach((d) => d.forEach((a) => (a.length = 0)));
    SCOPES.forEach((s, i) => {
      data[i][0].push(t);
      s.series.forEach(([name], k) => {
        const v = r[idx[name]];
        data[i][k + 1].push(v == null ? null : v * (s.scale || 1));
      });
    });
    names.forEach((n, i) => (hh.last[n] = r[i]));
    hh.rows++;
  }
  const tEnd = data[0][0].length ? data[0][0][data[0][0].length - 1] : 0;
  data.forEach((d) => {
    let cut = 0;
    while (cut < d[0].length && d[0][cut] < tEnd - WINDOW_S) cut++;
    if (cut) d.forEach((a) => a.splice(0, cut));
  });
}

let dirty = false;
function redraw() {
  if (dirty) {
    hh.plots.forEach((p, i) => p.setData(data[i]));
    dirty = false;
  }
  requestAnimationFrame(redraw);
}

function connect() {
  const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
  const ws = new WebSocket(`${proto}//${location.host}/api/stream?signals=${SIGNALS.join(',')}&rate=${RATE}`);
  let names = [];
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === 'hello') { names = m.signals; return; }
    hh.frames++;
    hh.dropped = m.dropped;
    onRows(names, m.rows);
    dirty = true;
  };
  ws.onclose = () => setTimeout(connect, 1000);
}

// ---- status and timing ----------------------------------------------------------------
const us = (ns) => (ns / 1000).toFixed(1) + ' µs';
async function pollStatus() {
  try {
    const s = await api('GET', '/api/status');
    hh.status = s;
    const b = $('state');
    b.textContent = s.state;
    b.className = 'badge ' + s.state;
    $('simtime').textContent = s.sim_time.toFixed(3);
    $('tet').textContent = `${us(s.tet_last_ns)} / ${us(s.tet_mean_ns)} / ${us(s.tet_max_ns)}`;
    $('late').textContent = `${us(s.lateness_last_ns)} / ${us(s.lateness_max_ns)}`;
    $('periods').textContent = `${s.periods_elapsed} / ${s.steps_done} / ${s.periods_skipped}`;
    $('overruns').textContent = s.overruns;
    $('watchdog').textContent = (s.watchdog.tripped ? 'TRIPPED' : 'ok') + `, ${s.watchdog.trips} trips`;
    $('frames').textContent = `${s.frames.received} / ${s.frames.rejected}`;
    $('stream').textContent = `${s.stream.rows_pushed} / ${s.stream.rows_dropped}`;
    $('mine').textContent = `${hh.frames} / ${hh.dropped}`;
    drawHist(s.lateness_histogram);
    const r = s.recording;
    $('rec-info').textContent = r.active ? `recording ${r.name}: ${r.rows} rows, ${r.seconds.toFixed(1)} s` : (r.name ? `last: ${r.name}, ${r.rows} rows` : 'not recording');
    showFiles(r.files);
    await showFaults();
  } catch (e) {
    msg('status: ' + e.message, true);
  }
  setTimeout(pollStatus, 500);
}

function fmtNs(ns) {
  return ns >= 1e6 ? ns / 1e6 + ' ms' : ns >= 1e3 ? ns / 1e3 + ' µs' : ns + ' ns';
}
function drawHist(h) {
  const el = $('hist');
  const c = h.counts;
  const max = Math.max(1, ...c.map((x) => Math.log10(1 + x)));
  if (el.children.length !== c.length) {
    el.innerHTML = '';
    c.forEach(() => el.appendChild(document.createElement('div')));
    const lab = document.createElement('div');
    lab.className = 'histlabels';
    lab.innerHTML = '<span>&lt;1 µs</span><span>10 µs</span><span>100 µs</span><span>1 ms</span><span>10 ms</span><span>≥100 ms</span>';
    el.after(lab);
  }
  c.forEach((x, i) => {
    const d = el.children[i];
    d.style.height = (100 * Math.log10(1 + x)) / max + '%';
    d.title = `[${fmtNs(h.lower_edges_ns[i])}, …): ${x}`;
  });
}

// Download links of the recordings (same origin: the token cookie goes with them).
let filesShown = '';
function showFiles(files) {
  const key = JSON.stringify(files);
  if (key === filesShown) return;
  filesShown = key;
  const el = $('rec-files');
  el.innerHTML = '';
  for (const f of files) {
    const a = document.createElement('a');
    a.href = '/api/record/' + encodeURIComponent(f.name);
    a.download = f.name;
    a.textContent = `${f.name} (${f.bytes} B)`;
    el.appendChild(a);
    el.appendChild(document.createTextNode(' '));
  }
}

// ---- parameters -----------------------------------------------------------------------
async function loadParams() {
  const { params } = await api('GET', '/api/params');
  const t = $('params');
  t.innerHTML = '';
  let group = '';
  for (const p of params) {
    if (p.group !== group) {
      group = p.group;
      const g = t.insertRow();
      g.className = 'group';
      g.insertCell().textContent = group;
      g.cells[0].colSpan = 3;
    }
    const row = t.insertRow();
    row.dataset.name = p.name;
    const n = row.insertCell();
    n.className = 'name';
    n.textContent = p.name;
    n.title = p.description;
    const v = row.insertCell();
    const inp = document.createElement('input');
    inp.name = p.name;
    inp.value = p.value == null ? '' : String(p.value);
    inp.placeholder = p.value == null ? '(scenario)' : '';
    const err = document.createElement('span');
    err.className = 'err';
    inp.addEventListener('keydown', async (ev) => {
      if (ev.key !== 'Enter') return;
      const x = Number(inp.value);
      err.textContent = '';
      inp.classList.remove('bad', 'good');
      try {
        if (inp.value.trim() === '' || !Number.isFinite(x)) throw new Error(`${p.name}: enter a number`);
        await api('PUT', '/api/params', { [p.name]: x });
        inp.classList.add('good');
        msg(`${p.name} = ${x}`);
      } catch (e) {
        inp.classList.add('bad');
        err.textContent = e.message;
      }
    });
    v.appendChild(inp);
    v.appendChild(err);
    const u = row.insertCell();
    u.innerHTML = `<span class="range">${p.range}</span>`;
  }
}

// ---- faults ---------------------------------------------------------------------------
// The list (scripted and live, by id) with a Clear button each, refreshed with the status.
let faultsShown = '';
async function showFaults() {
  const { faults } = await api('GET', '/api/faults');
  hh.faults = faults;
  const key = JSON.stringify(faults.map((f) => [f.id, f.state]));
  if (key === faultsShown) return;
  faultsShown = key;
  const t = $('fault-list');
  t.innerHTML = '';
  for (const f of faults) {
    const row = t.insertRow();
    row.dataset.id = String(f.id);
    row.className = 'fault ' + f.state;
    row.insertCell().textContent = '#' + f.id;
    row.insertCell().textContent = f.type + (f.signal ? ':' + f.signal : '') + (f.value != null ? ' = ' + f.value : '');
    row.insertCell().textContent = `${f.start.toFixed(2)}–${f.end == null ? '∞' : f.end.toFixed(2)} s, ${f.state} (${f.source})`;
    const b = document.createElement('button');
    b.textContent = 'Clear';
    b.className = 'fault-clear';
    b.addEventListener('click', async () => {
      try { await api('DELETE', '/api/faults/' + f.id); msg(`fault #${f.id} cleared`); await showFaults(); }
      catch (e) { msg(e.message, true); }
    });
    row.insertCell().appendChild(b);
  }
}
$('fault-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  const form = ev.target.elements;
  const body = { type: form.type.value.trim() };
  if (form.signal.value.trim()) body.signal = form.signal.value.trim();
  for (const k of ['value', 'start', 'end']) {
    const v = form[k].value.trim();
    if (v === '') continue;
    const x = Number(v);
    if (!Number.isFinite(x)) { $('fault-err').textContent = `${k}: enter a number`; return; }
    body[k] = x;
  }
  $('fault-err').textContent = '';
  try {
    const f = await api('POST', '/api/faults', body);
    msg(`fault #${f.id} added`);
    await showFaults();
  } catch (e) {
    $('fault-err').textContent = e.message;
  }
});

// ---- buttons --------------------------------------------------------------------------
function button(id, f) {
  $(id).addEventListener('click', async () => {
    try { const r = await f(); msg(id.replace('btn-', '').replace('rec-', 'record ') + ': ok' + (r && r.rows != null ? `, ${r.rows} rows` : '')); }
    catch (e) { msg(e.message, true); }
  });
}
button('btn-start', () => api('POST', '/api/start'));
button('btn-stop', () => api('POST', '/api/stop'));
button('btn-reset', async () => { const r = await api('POST', '/api/reset'); await loadParams(); return r; });
button('rec-start', () => api('POST', '/api/record/start', { name: $('rec-name').value }));
button('rec-stop', () => api('POST', '/api/record/stop'));

makeScopes();
connect();
requestAnimationFrame(redraw);
pollStatus();
loadParams().catch((e) => msg('parameters: ' + e.message, true));
