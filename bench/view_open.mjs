// Opens mtk view pages in headless chromium, in real time (not the tests' virtual time),
// through the DevTools protocol on a pipe, and prints one JSON line per page: the wall time
// from navigation to the page's ready flag, the page's own load time, and the median time
// to pose and draw a frame while playing and between frames (SwiftShader: the CPU draws).
//   node bench/view_open.mjs PAGE.html... [--runs N]
import { spawn } from 'node:child_process';
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

const args = process.argv.slice(2);
const runsAt = args.indexOf('--runs');
const runs = runsAt >= 0 ? Number(args.splice(runsAt, 2)[1]) : 3;
const pages = args;
if (!pages.length) throw new Error('usage: node bench/view_open.mjs PAGE.html... [--runs N]');

function browser() {
  const profile = mkdtempSync(join(tmpdir(), 'mtk-view-bench-'));
  const child = spawn('chromium', ['--headless', '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    `--user-data-dir=${profile}`, '--window-size=960,600', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--remote-debugging-pipe', 'about:blank'], { stdio: ['ignore', 'ignore', 'ignore', 'pipe', 'pipe'] });
  let id = 0, buffer = '';
  const waiting = new Map();
  child.stdio[4].on('data', (chunk) => {
    buffer += chunk.toString();
    let end;
    while ((end = buffer.indexOf('\0')) >= 0) {
      const message = JSON.parse(buffer.slice(0, end));
      buffer = buffer.slice(end + 1);
      const done = waiting.get(message.id);
      if (!done) continue;
      waiting.delete(message.id);
      message.error ? done.reject(new Error(JSON.stringify(message.error))) : done.resolve(message.result);
    }
  });
  const send = (method, params = {}, sessionId) => new Promise((resolve, reject) => {
    waiting.set(++id, { resolve, reject });
    child.stdio[3].write(JSON.stringify({ id, method, params, sessionId }) + '\0');
  });
  return { send, close: () => send('Browser.close').catch(() => {}) };
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];

async function open(b, page) {
  const { targetId } = await b.send('Target.createTarget', { url: 'about:blank' });
  const { sessionId } = await b.send('Target.attachToTarget', { targetId, flatten: true });
  const value = async (expression) =>
    (await b.send('Runtime.evaluate', { expression, returnByValue: true }, sessionId)).result.value;
  const started = Date.now();
  await b.send('Page.navigate', { url: 'file://' + resolve(page) + '?bench=240' }, sessionId);
  let ready;
  while (!(ready = await value('document.documentElement.dataset.ready === "true"'))) {
    if (await value('document.documentElement.dataset.error || ""')) throw new Error(await value('document.documentElement.dataset.error'));
    if (Date.now() - started > 120000) throw new Error(page + ': not ready after 120 s');
    await sleep(10);
  }
  const wall = Date.now() - started;
  while (!(await value('"drawMs" in document.documentElement.dataset'))) await sleep(50);
  const data = await value('({...document.documentElement.dataset})');
  const marks = await value('Object.fromEntries(performance.getEntriesByType("mark").map((m) => [m.name, m.startTime]))');
  await b.send('Target.closeTarget', { targetId });
  return { wall, load: Number(data.loadMs), draw: Number(data.drawMs), tick: Number(data.tickMs), marks };
}

const b = browser();
try {
  for (const page of pages) {
    const results = [];
    for (let r = 0; r < runs; ++r) results.push(await open(b, page));
    console.log(JSON.stringify({
      page, runs,
      ready_ms: median(results.map((x) => x.wall)),
      page_load_ms: median(results.map((x) => x.load)),
      draw_ms: median(results.map((x) => x.draw)),
      frame_interval_ms: median(results.map((x) => x.tick)),
      // Milliseconds since navigation at which the page had decoded the clips, built the
      // figures and measured them (the rest to ready: the first draw).
      marks: Object.fromEntries(Object.keys(results[0].marks).map((k) => [k, Math.round(median(results.map((x) => x.marks[k])))])),
    }));
  }
} finally {
  await b.close();
}
