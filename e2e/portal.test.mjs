// End-to-end test of the portal page in Debian's chromium, driven by playwright-core,
// against a running `dcr serve` at $DCR_URL (scripts/e2e.sh starts one).
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { chromium } from 'playwright-core';

const BASE = (process.env.DCR_URL || 'http://127.0.0.1:8080').replace(/\/$/, '');
const SHOTS = resolve(process.env.DCR_E2E_ARTIFACTS || '../target/e2e');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
// Chromium's own background traffic is refused by this machine's closed network.
const ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
];
const RESULT_TABLES = [
  'counterweights', 'objective', 'rms', 'comparison', 'modes', 'frf',
  'critical', 'safe-bands', 'response', 'verification',
];

let profile;
let context;
let page;
const pageErrors = [];

/** Body rows of a result table with the numbers in their cells. */
async function tableRows(name) {
  return page.$$eval(`table[data-table="${name}"] tbody tr`, (rows) => rows.map((tr) => ({
    head: tr.querySelector('th') ? tr.querySelector('th').textContent : '',
    numbers: [...tr.querySelectorAll('td')].map((td) => Number(td.textContent)).filter(Number.isFinite),
  })));
}

async function jsonDocument() {
  return JSON.parse(await page.inputValue('#json'));
}

async function submitAndWaitFinished(status, timeout = 60_000) {
  await page.click('#submit');
  await page.waitForFunction(
    (want) => document.querySelector('#run-status').textContent === want,
    status,
    { timeout },
  );
}

describe('portal page', () => {
  before(async () => {
    mkdirSync(SHOTS, { recursive: true });
    profile = mkdtempSync(join(tmpdir(), 'dcr-e2e-chromium-'));
    context = await chromium.launchPersistentContext(profile, {
      executablePath: CHROMIUM,
      headless: true,
      args: ARGS,
      viewport: { width: 1360, height: 900 },
    });
    page = context.pages()[0] || (await context.newPage());
    page.on('pageerror', (e) => pageErrors.push(e.message));
    page.on('console', (m) => {
      if (/Content[- ]Security[- ]Policy/i.test(m.text())) pageErrors.push(m.text());
    });
    page.setDefaultTimeout(30_000);
  });

  after(async () => {
    if (context) await context.close();
    if (profile) rmSync(profile, { recursive: true, force: true });
  });

  it('loads the paper preset into the form and the JSON editor', async () => {
    const response = await page.goto(`${BASE}/`);
    assert.equal(response.status(), 200);
    assert.match(response.headers()['content-security-policy'], /default-src 'self'/);
    await page.waitForSelector('form[data-ready="true"]');
    const doc = await jsonDocument();
    assert.equal(doc.counterweights.length, 4);
    assert.equal(doc.mechanism.crank_mm, 141.4);
    assert.equal(await page.locator('#cw-rows tr').count(), 4);
    assert.equal(await page.inputValue('[data-pointer="/counterweights/1/max_kg"]'), '10');
    assert.equal(await page.inputValue('[data-pointer="/speeds/cs/rpm"]'), '2000');
    for (const analysis of ['modal', 'frf', 'critical_speeds', 'response', 'verification']) {
      assert.ok(await page.isChecked(`[data-pointer="/analysis/${analysis}"]`), analysis);
    }
  });

  it('submits the preset job, follows it to success and shows the result tables', { timeout: 120_000 }, async () => {
    await page.check('[data-pointer="/balance/compare"]');
    assert.equal((await jsonDocument()).balance.compare, true, 'the form edits the JSON');
    await submitAndWaitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="rms"]');
    for (const name of RESULT_TABLES) {
      const rows = await tableRows(name);
      assert.ok(rows.length > 0, `table ${name} has rows`);
      for (const row of rows) {
        if (name === 'objective' && row.head === 'Termination') continue;
        assert.ok(row.numbers.length > 0, `table ${name}, row ${row.head}: numbers`);
      }
    }
    assert.equal((await tableRows('rms')).length, 8, 'Fx Fy Fz F Tx Ty Tz T');
    assert.equal((await tableRows('modes')).length, 6, 'six modes');
    assert.equal((await tableRows('frf')).length, 6, 'Table 5 matches every mode');
    const fx = (await tableRows('rms')).find((r) => r.head.startsWith('Fx'));
    assert.ok(fx.numbers[2] > 90, `Fx is reduced by more than 90 % on CS: ${fx.numbers}`);
    assert.equal(await page.$eval('#run-progress', (p) => p.value), 1);

    const id = await page.textContent('#run-id');
    const listed = page.locator('#job-list li.current .status');
    await listed.waitFor();
    assert.equal(await listed.textContent(), 'succeeded', `job ${id} is listed as succeeded`);
  });

  it('shows every plot of the job', { timeout: 60_000 }, async () => {
    const spec = await (await fetch(`${BASE}/openapi.json`)).json();
    const plotsServed = Object.keys(spec.paths).some((p) => p.startsWith('/v1/jobs/{id}/plots'));
    await page.waitForFunction(() => ['done', 'unavailable', 'error'].includes(document.querySelector('#plots').dataset.state));
    const state = await page.$eval('#plots', (el) => el.dataset.state);
    if (!plotsServed) {
      assert.equal(state, 'unavailable', 'without plot endpoints the page says so');
      assert.match(await page.textContent('#plots-note'), /not available/);
      return;
    }
    assert.equal(state, 'done', `the server documents /v1/jobs/{id}/plots but the page could not list the plots: ${await page.textContent('#plots-note')}`);
    const images = await page.$$eval('#plots img', (imgs) => imgs.map((img) => ({
      name: img.dataset.plot, complete: img.complete, width: img.naturalWidth,
    })));
    assert.ok(images.length > 0, 'the job has plots');
    for (const img of images) assert.ok(img.complete && img.width > 0, `plot ${img.name} loaded`);
  });

  it('saves a screenshot of the result', async () => {
    await page.screenshot({ path: join(SHOTS, 'portal.png'), fullPage: true });
  });

  it('keeps the form in step with edits to the JSON', async () => {
    const doc = await jsonDocument();
    doc.speeds.cs.rpm = 2500;
    doc.counterweights.pop();
    await page.fill('#json', JSON.stringify(doc, null, 2));
    assert.equal(await page.inputValue('[data-pointer="/speeds/cs/rpm"]'), '2500');
    assert.equal(await page.locator('#cw-rows tr').count(), 3);
    await page.click('#reset');
    assert.equal(await page.locator('#cw-rows tr').count(), 4);
  });

  it('shows a rejected value next to its field, and the rest under the JSON editor', { timeout: 60_000 }, async () => {
    const max = page.locator('[data-pointer="/counterweights/0/max_kg"]');
    await max.fill('0.001');
    assert.equal((await jsonDocument()).counterweights[0].max_kg, 0.001);
    await page.click('#submit');
    const note = page.locator('#cw-rows tr:first-child td:has([data-pointer="/counterweights/0/max_kg"]) .field-error');
    await note.first().waitFor();
    assert.match(await note.first().textContent(), /min_kg <= max_kg/);
    assert.equal(await max.getAttribute('aria-invalid'), 'true');
    await page.locator('fieldset:has(#cw-rows)').screenshot({ path: join(SHOTS, 'portal-errors.png') });

    const doc = await jsonDocument();
    doc.counterweights[0].max_kg = 10;
    doc.no_such_field = 1;
    await page.fill('#json', JSON.stringify(doc));
    assert.equal(await max.getAttribute('aria-invalid'), null, 'editing clears the old errors');
    await page.click('#submit');
    await page.locator('#json-errors li').first().waitFor();
    assert.match(await page.textContent('#json-errors'), /\/no_such_field.*unknown field/);
    assert.ok(await page.isHidden('#banner'), 'a 422 is not a banner error');
  });

  it('follows a long job live and cancels it', { timeout: 90_000 }, async () => {
    await page.click('#reset');
    const doc = await jsonDocument();
    doc.balance = { solver: 'particle_swarm', swarm_size: 1000, max_iters: 100000, tolerance: 0, polish: false };
    doc.analysis = false;
    await page.fill('#json', JSON.stringify(doc));
    const previous = await page.textContent('#run-id');
    await page.click('#submit');
    await page.waitForFunction((old) => document.querySelector('#run-id').textContent !== old, previous);
    // About 1000 swarm iterations a second: the bar moves within a few seconds.
    await page.waitForFunction(() => document.querySelector('#run-progress').value > 0.001);
    assert.match(await page.textContent('#run-detail'), /iteration [1-9]\d* of at most 100000/);
    assert.equal(await page.textContent('#run-status'), 'running');
    await page.click('#run-cancel');
    await page.waitForFunction(() => document.querySelector('#run-status').textContent === 'cancelled', null, { timeout: 60_000 });
    assert.ok(await page.isHidden('#run-cancel'));
  });

  it('with a token, sends it on every call and long-polls instead of SSE', { timeout: 90_000 }, async () => {
    // This server has authentication off, so any token is accepted and ignored.
    const calls = [];
    const record = (request) => {
      if (new URL(request.url()).pathname.startsWith('/v1/')) calls.push({ url: request.url(), auth: request.headers().authorization });
    };
    page.on('request', record);
    await page.fill('#token', 'e2e-token');
    await page.click('#token-form button[type="submit"]');
    assert.equal(await page.evaluate(() => localStorage.getItem('dcr.token')), 'e2e-token');
    await page.click('#reset');
    await page.uncheck('[data-pointer="/analysis/response"]');
    assert.equal((await jsonDocument()).analysis.response, false);
    await submitAndWaitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="modes"]');
    assert.equal(await page.locator('table[data-table="response"]').count(), 0, 'the switched-off analysis has no table');
    await page.waitForFunction(() => ['done', 'unavailable', 'error'].includes(document.querySelector('#plots').dataset.state));
    const blobs = await page.$$eval('#plots img', (imgs) => imgs.map((img) => img.src));
    for (const src of blobs) assert.match(src, /^blob:/, 'plots fetched with the token');
    page.off('request', record);
    assert.ok(calls.some((c) => /wait_s=10/.test(c.url)), 'long-polled the job');
    assert.ok(!calls.some((c) => c.url.endsWith('/events')), 'no EventSource with a token');
    for (const c of calls) assert.equal(c.auth, 'Bearer e2e-token', c.url);
    await page.fill('#token', '');
    await page.click('#token-form button[type="submit"]');
  });

  it('raised no script errors or policy violations', () => {
    assert.deepEqual(pageErrors, []);
  });
});
