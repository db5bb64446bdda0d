// Load-time figures of a viewer page (docs/results/viewer.md), not a test:
//   node <build>/web/test/measure_load.mjs <page>/index.html [--chromium /usr/bin/chromium] [--screenshot out.png]
// Prints the sizes of the page's files, the time until the scripts ran
// (domInteractive), until the first frame was drawn, and the frame rate
// while playing, in headless Chromium with software WebGL (SwiftShader).
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const argv = process.argv.slice(2);
const index = argv[0];
const opt = (name, dflt) => {
  const i = argv.indexOf(`--${name}`);
  return i >= 0 ? argv[i + 1] : dflt;
};
if (!index || !fs.existsSync(index)) {
  console.error('usage: measure_load.mjs <page>/index.html [--chromium <path>] [--screenshot <png>]');
  process.exit(2);
}
const dir = path.dirname(index);
for (const f of ['index.html', 'skelcap-viewer.js', 'data.js'])
  console.log(`${f}: ${(fs.statSync(path.join(dir, f)).size / 1024).toFixed(0)} KiB`);

const browser = await chromium.launch({
  executablePath: opt('chromium', '/usr/bin/chromium'),
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
page.setDefaultTimeout(300000);
const t0 = Date.now();
await page.goto(pathToFileURL(index).href);
await page.waitForFunction(() => window.skelcapViewer && window.skelcapViewer.renders >= 1);
const firstFrameMs = Date.now() - t0;
const nav = await page.evaluate(() => performance.getEntriesByType('navigation')[0].domInteractive);
const frames = await page.evaluate(() => window.skelcapViewer.numFrames);
const fps = await page.evaluate(async () => {
  const v = window.skelcapViewer;
  v.play();
  const r0 = v.renders;
  await new Promise((res) => setTimeout(res, 5000));
  v.pause();
  return (v.renders - r0) / 5;
});
const timings = await page.evaluate(() => window.skelcapViewer.timings);
console.log(`frames: ${frames}`);
console.log(`in the page (ms): ${JSON.stringify(timings, (k, v) => (typeof v === 'number' ? Math.round(v) : v))}`);
console.log(`scripts ran (domInteractive): ${nav.toFixed(0)} ms`);
console.log(`first frame drawn: ${firstFrameMs} ms after navigation start`);
console.log(`rendered frames per second while playing: ${fps.toFixed(1)}`);
const shot = opt('screenshot', '');
if (shot) {
  await page.evaluate((k) => window.skelcapViewer.setFrame(k), Math.floor(frames / 2));
  await page.screenshot({ path: shot });
  console.log(`screenshot: ${shot}`);
}
await browser.close();
