#!/usr/bin/env node
// Drives a progression page written by `morphage age` (examples/cli/progression_page.hpp) in the
// system's headless Chromium through puppeteer-core and checks what a person would do with it:
// it loads nothing but data: URIs, shows frame 0, the age slider (by 'input' events and by the
// keyboard) and the "shading only" checkbox switch the one visible image to the right frame's
// textured or shading PNG, the age label follows, and every shown image decodes to the size that
// its own PNG header states.
//
//   node check_progression_page.js PAGE.html [EXPECTED_AGES_CSV]
//
// The expected images are taken from the page file's text, independently of its script: the
// data:image/png URIs in document order are frame 0 render, frame 0 shading, frame 1 render, ...
// With EXPECTED_AGES_CSV (e.g. "25,47.5,70") the number of frames and the label of each must match.
// Environment: CHROMIUM (default /usr/bin/chromium); PROGRESSION_SCREENSHOT=out.png saves a
// screenshot of frame 1 with shading off. Exit 0 on pass, 1 on failure (with the reason).
'use strict';

const fs = require('fs');
const path = require('path');
const url = require('url');

const started = Date.now();
function fail(msg) {
  console.error(`check_progression_page: FAIL: ${msg}`);
  process.exit(1);
}

const args = process.argv.slice(2);
if (args.length < 1 || args.length > 2) fail('usage: node check_progression_page.js PAGE.html [EXPECTED_AGES_CSV]');
const pagePath = path.resolve(args[0]);
const expectedAges = args.length > 1 ? args[1].split(',').map((s) => s.trim()) : null;
if (expectedAges && expectedAges.some((a) => a === '' || !Number.isFinite(Number(a))))
  fail(`EXPECTED_AGES_CSV '${args[1]}' is not a comma-separated list of numbers`);

let puppeteer;
try {
  puppeteer = require('puppeteer-core');
} catch (e) {
  fail(`puppeteer-core is not installed in ${path.join(__dirname, 'node_modules')} (${e.code || e.message}); ` +
       'run scripts/install-deps.sh (it runs npm ci --prefix tests/browser)');
}
const chromium = process.env.CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(chromium)) fail(`no Chromium at ${chromium}; run scripts/install-deps.sh (Debian package chromium)`);
if (!fs.existsSync(pagePath)) fail(`no page at ${pagePath}`);

// ---- What the page must show, from its text. ----
const html = fs.readFileSync(pagePath, 'latin1');
const uris = html.match(/data:image\/png;base64,[A-Za-z0-9+/]+={0,2}/g) || [];
if (uris.length === 0 || uris.length % 2 !== 0)
  fail(`expected an even, non-zero number of data:image/png URIs (render and shading per frame), found ${uris.length}`);
const frameCount = uris.length / 2;
if (expectedAges && expectedAges.length !== frameCount)
  fail(`page embeds ${frameCount} frames, expected ${expectedAges.length} (ages ${expectedAges.join(', ')})`);
if (new Set(uris).size !== uris.length) console.warn('check_progression_page: warning: some frame PNGs are identical');
// Width and height from the PNG's IHDR chunk (bytes 16..23 of the file).
function pngSize(uri) {
  const b = Buffer.from(uri.slice(uri.indexOf(',') + 1), 'base64');
  if (b.length < 24 || b.toString('latin1', 1, 4) !== 'PNG' || b.toString('latin1', 12, 16) !== 'IHDR')
    fail(`an embedded image is not a PNG (${b.length} bytes)`);
  return { w: b.readUInt32BE(16), h: b.readUInt32BE(20) };
}
// Length and two FNV-1a hashes of a string, as text; runs in the page too (by its source).
function digest(str) {
  let a = 0x811c9dc5, b = 0x01000193 ^ 0x5bd1e995;
  for (let i = 0; i < str.length; ++i) {
    const c = str.charCodeAt(i);
    a = Math.imul(a ^ c, 0x01000193) >>> 0;
    b = Math.imul(b ^ c, 0x01000193 + 2) >>> 0;
  }
  return `${str.length}:${a.toString(16)}:${b.toString(16)}`;
}
const uriDigests = uris.map(digest);
const frames = [];
for (let i = 0; i < frameCount; ++i)
  frames.push({ render: uris[2 * i], shading: uris[2 * i + 1], renderSize: pngSize(uris[2 * i]),
                shadingSize: pngSize(uris[2 * i + 1]) });

(async () => {
  const watchdog = setTimeout(() => fail('timed out after 90 s'), 90000);
  let browser;
  try {
    browser = await puppeteer.launch({
      executablePath: chromium,
      headless: true,
      args: ['--headless=new', '--no-sandbox', '--disable-gpu'],
    });
  } catch (e) {
    fail(`cannot start Chromium ${chromium}: ${e.message.split('\n')[0]}`);
  }
  const problems = [];
  try {
    const page = await browser.newPage();
    await page.setViewport({ width: 800, height: 700 });
    const pageUrl = url.pathToFileURL(pagePath).href;
    // Every request but the page itself and data: URIs is recorded and aborted.
    const foreign = [];
    await page.setRequestInterception(true);
    page.on('request', (req) => {
      const u = req.url();
      if (u.startsWith('data:') || (u === pageUrl && req.isNavigationRequest())) {
        req.continue();
      } else {
        foreign.push(u);
        req.abort();
      }
    });
    // Loads that the page's own Content-Security-Policy blocks never reach the network: record
    // those too, as well as script errors and console errors.
    await page.evaluateOnNewDocument(() => {
      window.__violations = [];
      document.addEventListener('securitypolicyviolation', (e) => window.__violations.push(e.blockedURI + ' (' + e.violatedDirective + ')'));
    });
    await page.evaluateOnNewDocument(`window.__morphageDigest = ${digest.toString()};`);
    const scriptErrors = [];
    page.on('pageerror', (e) => scriptErrors.push(String(e.message || e)));
    page.on('console', (m) => { if (m.type() === 'error') scriptErrors.push('console: ' + m.text()); });

    const response = await page.goto(pageUrl, { waitUntil: 'load', timeout: 30000 });
    if (!response && !pageUrl.startsWith('file:')) problems.push('no response for the page');

    // ---- Structure. ----
    const dom = await page.evaluate(() => {
      const s = document.getElementById('age');
      const sh = document.getElementById('shading');
      const external = [];
      for (const el of document.querySelectorAll('[src], [href], [srcset], [poster], [data]')) {
        for (const a of ['src', 'href', 'srcset', 'poster', 'data']) {
          const v = el.getAttribute(a);
          if (v !== null && !v.startsWith('data:') && !v.startsWith('#')) external.push(`<${el.tagName.toLowerCase()} ${a}="${v.slice(0, 80)}">`);
        }
      }
      return {
        faces: document.querySelectorAll('#face').length,
        faceTag: document.getElementById('face') && document.getElementById('face').tagName,
        slider: s && { tag: s.tagName, type: s.type, min: s.min, max: s.max, step: s.step },
        label: !!document.getElementById('age-label'),
        shading: sh && { tag: sh.tagName, type: sh.type },
        external,
        title: document.title,
      };
    });
    if (dom.faces !== 1 || dom.faceTag !== 'IMG') fail(`expected exactly one <img id="face">, found ${dom.faces} (${dom.faceTag})`);
    if (!dom.slider || dom.slider.tag !== 'INPUT' || dom.slider.type !== 'range') fail('no <input type="range" id="age">');
    if (dom.slider.min !== '0' || dom.slider.max !== String(frameCount - 1) || dom.slider.step !== '1')
      fail(`slider min/max/step are ${dom.slider.min}/${dom.slider.max}/${dom.slider.step}, expected 0/${frameCount - 1}/1`);
    if (!dom.label) fail('no element id="age-label"');
    if (!dom.shading || dom.shading.tag !== 'INPUT' || dom.shading.type !== 'checkbox') fail('no <input type="checkbox" id="shading">');
    if (dom.external.length) fail(`elements referring to non-data URIs: ${dom.external.join(', ')}`);

    // ---- The state shown. ----
    // The shown src comes back as a digest (the same function in the page and here): a whole
    // data URI through the DevTools protocol costs about half a second per state on a 10 MB page.
    const state = async () => page.evaluate(async () => {
      const img = document.getElementById('face');
      let decoded = true;
      try { await img.decode(); } catch (e) { decoded = false; }
      return { src: window.__morphageDigest(img.getAttribute('src') || ''), w: img.naturalWidth, h: img.naturalHeight, decoded,
               complete: img.complete, label: document.getElementById('age-label').textContent.trim(),
               value: document.getElementById('age').value, shading: document.getElementById('shading').checked };
    });
    const labels = [];
    let checks = 0;
    const expect = async (i, shading, how) => {
      const s = await state();
      const f = frames[i];
      const want = digest(shading ? f.shading : f.render);
      const size = shading ? f.shadingSize : f.renderSize;
      const what = `${how}: frame ${i} ${shading ? 'shading' : 'textured'}`;
      if (s.value !== String(i)) fail(`${what}: slider value is ${s.value}`);
      if (s.shading !== shading) fail(`${what}: shading checkbox is ${s.shading ? 'on' : 'off'}`);
      if (s.src !== want) {
        const at = uriDigests.indexOf(s.src);
        fail(`${what}: img shows ${at < 0 ? `an image that is not embedded in the page text (${s.src})` : `embedded image ${at} (frame ${at >> 1} ${at % 2 ? 'shading' : 'textured'})`}`);
      }
      if (!s.decoded || !s.complete || s.w <= 0) fail(`${what}: image did not decode (naturalWidth ${s.w})`);
      if (s.w !== size.w || s.h !== size.h) fail(`${what}: decoded ${s.w}x${s.h}, its PNG header says ${size.w}x${size.h}`);
      if (expectedAges) {
        if (s.label === '' || Number(s.label) !== Number(expectedAges[i])) fail(`${what}: age label '${s.label}', expected ${expectedAges[i]}`);
      } else if (s.label === '' || !Number.isFinite(Number(s.label))) {
        fail(`${what}: age label '${s.label}' is not a number`);
      }
      if (labels[i] === undefined) labels[i] = s.label;
      else if (labels[i] !== s.label) fail(`${what}: age label '${s.label}', earlier '${labels[i]}' for the same frame`);
      ++checks;
    };
    const setSlider = (i) => page.evaluate((v) => {
      const s = document.getElementById('age');
      s.value = String(v);
      s.dispatchEvent(new Event('input', { bubbles: true }));
    }, i);

    await expect(0, false, 'on load');
    for (let i = 1; i < frameCount; ++i) { await setSlider(i); await expect(i, false, `input event to ${i}`); }
    await setSlider(0);
    await expect(0, false, 'input event back to 0');
    await page.focus('#age');
    for (let i = 1; i < frameCount; ++i) { await page.keyboard.press('ArrowRight'); await expect(i, false, `ArrowRight to ${i}`); }
    await page.keyboard.press('ArrowRight');  // at the end: stays
    await expect(frameCount - 1, false, 'ArrowRight past the end');
    await page.keyboard.press('ArrowLeft');
    if (frameCount > 1) await expect(frameCount - 2, false, 'ArrowLeft');
    // Shading toggle, by a real click on the checkbox, at every frame, and back.
    for (let i = 0; i < frameCount; ++i) {
      await setSlider(i);
      await page.click('#shading');
      await expect(i, true, `shading on at ${i}`);
      await page.click('#shading');
      await expect(i, false, `shading off at ${i}`);
    }
    // The toggle persists while the age changes (slider then keyboard).
    await setSlider(0);
    await page.click('#shading');
    await expect(0, true, 'shading on at 0');
    if (frameCount > 1) {
      await setSlider(1);
      await expect(1, true, 'input event to 1 with shading on');
      await page.focus('#age');
      await page.keyboard.press('ArrowLeft');
      await expect(0, true, 'ArrowLeft to 0 with shading on');
    }
    await page.click('#shading');
    await expect(0, false, 'shading off again');
    if (!expectedAges && new Set(labels).size !== labels.length) fail(`age labels are not distinct: ${labels.join(', ')}`);

    if (process.env.PROGRESSION_SCREENSHOT) {
      await setSlider(Math.min(1, frameCount - 1));
      await page.screenshot({ path: process.env.PROGRESSION_SCREENSHOT });
    }
    const violations = await page.evaluate(() => window.__violations);
    if (foreign.length) problems.push(`the page requested ${foreign.length} non-data URI(s): ${foreign.slice(0, 5).join(', ')}`);
    if (violations.length) problems.push(`the page tried to load blocked resources: ${violations.slice(0, 5).join(', ')}`);
    if (scriptErrors.length) problems.push(`script errors: ${scriptErrors.slice(0, 5).join(' | ')}`);
    const spawn = browser.process() ? browser.process().spawnargs : [];
    if (!spawn.includes('--headless=new')) problems.push(`Chromium was not started with --headless=new (${spawn.join(' ')})`);
    if (problems.length) fail(problems.join('; '));
    const version = await browser.version();
    console.log(`check_progression_page: OK: ${frameCount} frames (ages ${labels.join(', ')}), ${checks} states checked, ` +
                `no request but data: URIs, ${version}, ${((Date.now() - started) / 1000).toFixed(1)} s`);
  } catch (e) {
    problems.push(e.stack || String(e));
    fail(problems.join('; '));
  } finally {
    clearTimeout(watchdog);
    if (browser) await browser.close().catch(() => {});
  }
  process.exit(0);
})();
