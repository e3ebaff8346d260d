// Drives the viewer in headless chromium (playwright-core from server/web):
// node viewer_check.mjs URL SCREENSHOT.png CANVAS.png WEB_DIR
// SCREENSHOT.png: the page as a user sees it (overlays included);
// CANVAS.png: the WebGL canvas alone (toDataURL; the renderer keeps its
// drawing buffer), which the test counts mesh pixels in.
// Prints one line "RESULT {json}" with the frame counter before/after and
// what the page saw; exits non-zero when the page never counts frames.
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';

const [, , url, screenshot, canvasPng, webDir] = process.argv;
const require = createRequire(path.join(webDir, 'package.json'));
const { chromium } = require('playwright-core');

const browser = await chromium.launch({
  executablePath: process.env.HULLCAST_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  // root in CI: no sandbox; no GPU: WebGL through SwiftShader via ANGLE.
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
let exitCode = 0;
try {
  const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
  page.on('console', (m) => console.log('[page]', m.type(), m.text()));
  page.on('pageerror', (e) => console.log('[pageerror]', e.message));
  await page.goto(url, { waitUntil: 'load' });
  const counter = async () => Number(await page.textContent('#frame-counter'));
  await page.waitForFunction(() => Number(document.getElementById('frame-counter').textContent) >= 1, null,
                             { timeout: 60000 });
  const first = await counter();
  await page.waitForFunction((n) => Number(document.getElementById('frame-counter').textContent) >= n + 10, first,
                             { timeout: 60000 });
  const second = await counter();
  // Two animation frames so the last mesh is drawn before the screenshot.
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const dataUrl = await page.evaluate(() => document.getElementById('view').toDataURL('image/png'));
  fs.writeFileSync(canvasPng, Buffer.from(dataUrl.split(',')[1], 'base64'));
  // The canvas animates continuously; a page screenshot does not wait for it to be "stable".
  await page.screenshot({ path: screenshot, animations: 'allow', timeout: 60000 });
  const state = await page.evaluate(() => ({
    frames: window.hullcast.frames, vertexCount: window.hullcast.vertexCount,
    lastFrameId: window.hullcast.lastFrameId, fps: document.getElementById('fps').textContent,
    latency: document.getElementById('latency').innerText,
    webgl: !!document.getElementById('view').getContext('webgl2'),
  }));
  const record = await page.evaluate(async () => {
    const r = await fetch('/api/record', { method: 'POST', body: '{"action":"start"}' });
    return { status: r.status, body: await r.json() };
  });
  // The same page with Draco frames (three's DRACOLoader, WASM decoder from npm).
  await page.goto(url + '?encoding=draco', { waitUntil: 'load' });
  await page.waitForFunction(() => window.hullcast && (window.hullcast.shown || 0) >= 3, null, { timeout: 60000 });
  const draco = await page.evaluate(() => ({ shown: window.hullcast.shown, vertexCount: window.hullcast.vertexCount,
                                             bytes: window.hullcast.bytes }));
  console.log('RESULT ' + JSON.stringify({ first, second, ...state, record, draco }));
} catch (e) {
  console.log('ERROR ' + e.message);
  exitCode = 1;
} finally {
  await browser.close();
}
process.exit(exitCode);
