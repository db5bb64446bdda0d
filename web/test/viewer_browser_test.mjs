// CTest viewer/browser_test: the viewer page in headless Chromium (Debian's
// /usr/bin/chromium driven by playwright-core, pinned in web/package-lock.json).
//
// It makes a small synthetic capture, tracks it with hulls and medial points
// saved, writes the page with `skelcap view`, opens it from file://, and
// checks: no script error; the 3D canvas draws (many pixels differ from the
// background colour); scrubbing to another frame moves the skeleton (the
// exposed joint positions and the pixels both change); play advances the
// frame; the info panel shows the frame's status and error. It saves a
// screenshot in the work folder (viewer.png).
//
//   node viewer_browser_test.mjs --skelcap <binary> --work <dir> [--chromium <path>] [--frames N]
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith('--') ? [...acc, [a.slice(2), all[i + 1]]] : acc), []));
const skelcap = args.skelcap;
const work = args.work;
const chromiumPath = args.chromium || process.env.SKELCAP_CHROMIUM || '/usr/bin/chromium';
const frames = Number(args.frames || 4);
const tStart = Date.now();
const lap = (what) => console.log(`      ${what} at ${((Date.now() - tStart) / 1000).toFixed(1)} s`);
if (!skelcap || !work) {
  console.error('usage: viewer_browser_test.mjs --skelcap <binary> --work <dir> [--chromium <path>]');
  process.exit(2);
}
if (!fs.existsSync(chromiumPath)) {
  console.error(`viewer/browser_test: no Chromium at ${chromiumPath} (bash scripts/install-deps.sh installs the Debian package chromium)`);
  process.exit(1);
}

let passed = 0, failed = 0;
function check(cond, what) {
  if (cond) { ++passed; console.log(`ok    ${what}`); } else { ++failed; console.log(`FAIL  ${what}`); }
  return cond;
}

const run = (...cmd) => {
  const t0 = Date.now();
  execFileSync(skelcap, cmd, { stdio: ['ignore', 'ignore', 'inherit'] });
  console.log(`      skelcap ${cmd.join(' ')}  (${Date.now() - t0} ms)`);
};

fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
const cap = path.join(work, 'capture'), trk = path.join(work, 'track'), page = path.join(work, 'page');
run('synth', '--out', cap, '--frames', String(frames), '--no-images', '--no-background');
run('track', cap, '--out', trk, '--save-hulls', '--save-medial');
run('view', trk, '--capture', cap, '--out', page);
for (const f of ['index.html', 'skelcap-viewer.js', 'data.js'])
  check(fs.existsSync(path.join(page, f)), `the page has ${f}`);

lap('page written');
const browser = await chromium.launch({
  executablePath: chromiumPath,
  headless: true,
  // A container has no user namespaces for the sandbox and no GPU: WebGL
  // through SwiftShader (software), which Chromium only allows when asked.
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
lap('chromium launched');
try {
  const pageObj = await browser.newPage({ viewport: { width: 800, height: 520 } });
  // Generous: software WebGL on a loaded 2-core machine is slow.
  pageObj.setDefaultTimeout(120000);
  const errors = [];
  pageObj.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  pageObj.on('console', (m) => { if (m.type() === 'error') errors.push(`console error: ${m.text()}`); });
  const requests = [];
  pageObj.on('request', (r) => requests.push(r.url()));

  const t0 = Date.now();
  await pageObj.goto(pathToFileURL(path.join(page, 'index.html')).href);
  await pageObj.waitForFunction(() => window.skelcapViewer && window.skelcapViewer.renders >= 1);
  console.log(`      page ready in ${Date.now() - t0} ms`);
  check(errors.length === 0, `no script errors (${errors.join('; ') || 'none'})`);
  check(requests.every((u) => u.startsWith('file://')), 'every request is a local file (no network)');

  const state = await pageObj.evaluate(() => {
    const v = window.skelcapViewer;
    return { n: v.numFrames, frame: v.frame, hasPose: v.data.hasPose, cameras: v.data.cameras.length,
             truth: v.data.hasTruth, hulls: v.data.hasHulls, medial: v.data.hasMedial };
  });
  check(state.n === frames, `the page has the ${frames} frames (got ${state.n})`);
  check(state.cameras > 0 && state.truth, `cameras (${state.cameras}) and the truth are in the data`);
  check(state.hulls && state.medial, 'hull meshes and medial points are in the data');

  // Pixels of the 3D canvas that differ from the background colour, and the
  // canvas itself as bytes for comparisons.
  const grab = () => pageObj.evaluate(() => {
    const gl = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = gl.width;
    c.height = gl.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    const bg = [0x1d, 0x21, 0x27];
    let differ = 0;
    const sample = [];  // red of every 4th pixel, for comparing two frames
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 24) ++differ;
      if (i % 16 === 0) sample.push(px[i]);
    }
    return { differ, total: px.length / 4, bytes: sample };
  });
  const withPose = state.hasPose.map((h, i) => (h ? i : -1)).filter((i) => i >= 0);
  check(withPose.length >= 2, `at least two frames have a pose (${withPose.length})`);
  const a = withPose[0], b = withPose[withPose.length - 1];

  // setFrame renders the frame at once (the page renders only on changes).
  const setAndWait = async (i) => {
    const r0 = await pageObj.evaluate(() => window.skelcapViewer.renders);
    await pageObj.evaluate((k) => window.skelcapViewer.setFrame(k), i);
    await pageObj.waitForFunction((r) => window.skelcapViewer.renders > r, r0);
  };
  await setAndWait(a);
  const imgA = await grab();
  lap('frame a drawn and read');
  const jointsA = await pageObj.evaluate(() => window.skelcapViewer.fittedJoints());
  check(imgA.differ > 0.01 * imgA.total,
        `the 3D canvas draws (${imgA.differ} of ${imgA.total} pixels differ from the background)`);
  check(Array.isArray(jointsA) && jointsA.length === 15, 'frame a shows the 15 fitted joints');

  await setAndWait(b);
  const imgB = await grab();
  const jointsB = await pageObj.evaluate(() => window.skelcapViewer.fittedJoints());
  let maxMove = 0;
  for (let j = 0; j < 15; ++j) {
    maxMove = Math.max(maxMove, Math.hypot(jointsB[j][0] - jointsA[j][0], jointsB[j][1] - jointsA[j][1],
                                           jointsB[j][2] - jointsA[j][2]));
  }
  check(maxMove > 0.02, `scrubbing from frame ${a} to ${b} moves the skeleton (a joint moved ${(maxMove * 100).toFixed(1)} cm)`);
  let changed = 0;
  for (let i = 0; i < imgA.bytes.length; ++i) if (Math.abs(imgA.bytes[i] - imgB.bytes[i]) > 24) ++changed;
  check(changed > 50, `the canvas changed between the two frames (${changed} sampled pixels)`);

  // The data's own joints at frame b are what is shown.
  const expected = await pageObj.evaluate((i) => window.skelcapViewer.data.fitted(i).map((p) => p.toArray()), b);
  let worst = 0;
  for (let j = 0; j < 15; ++j)
    for (let k = 0; k < 3; ++k) worst = Math.max(worst, Math.abs(expected[j][k] - jointsB[j][k]));
  check(worst < 1e-6, 'the shown joints are the frame\'s data');

  const infoText = await pageObj.textContent('#info');
  const status = await pageObj.evaluate((i) => window.skelcapViewer.data.status[i], b);
  check(status && infoText.includes(status), `the info panel shows the status '${status}'`);
  check(/error [0-9.]+ mm/.test(infoText), 'the info panel shows the per-frame error against the truth');
  // The timeline marks the frames whose status is not plain tracking, in
  // the status's colour (STATUS_COLOURS of web/src/decode.js).
  const marks = await pageObj.evaluate(() => {
    const v = window.skelcapViewer;
    const colours = { initialized: [0x64, 0xb5, 0xf6], reinitialized: [0xff, 0xa7, 0x26],
                      limb_recovered: [0xff, 0xf1, 0x76], lost: [0xef, 0x53, 0x50] };
    const cls = (st, has) => (!has || st === 'suspect' || st === 'no_points' ? 'lost' : st in colours ? st : null);
    const want = new Set(v.data.status.map((st, i) => cls(st, v.data.hasPose[i])).filter((c) => c));
    const t = document.getElementById('timeline');
    const px = t.getContext('2d').getImageData(0, 0, t.width, t.height).data;
    const found = {};
    for (const c of want) {
      const [r, g, b] = colours[c];
      let n = 0;
      for (let i = 0; i < px.length; i += 4) if (px[i] === r && px[i + 1] === g && px[i + 2] === b) ++n;
      found[c] = n;
    }
    return found;
  });
  check(Object.keys(marks).length > 0 && Object.values(marks).every((n) => n > 0),
        `the timeline marks the flagged frames' statuses (${JSON.stringify(marks)})`);
  const slider = await pageObj.inputValue('#slider');
  check(Number(slider) === b, `the slider follows the frame (${slider})`);

  lap('scrubbed');
  // Play advances the frame.
  await pageObj.evaluate(() => window.skelcapViewer.setFrame(0));
  await pageObj.click('#play');
  await pageObj.waitForFunction(() => window.skelcapViewer.frame > 0);
  await pageObj.click('#play');
  check(!(await pageObj.evaluate(() => window.skelcapViewer.playing)), 'play then pause');

  lap('played');
  await setAndWait(Math.floor(frames / 2));
  await pageObj.screenshot({ path: path.join(work, 'viewer.png') });
  check(fs.statSync(path.join(work, 'viewer.png')).size > 10000, `screenshot ${path.join(work, 'viewer.png')}`);
  check(errors.length === 0, `still no script errors (${errors.join('; ') || 'none'})`);
} finally {
  await browser.close();
}

lap('done');
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
