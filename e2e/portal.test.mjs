// End-to-end test of the portal page in Debian's chromium, driven by playwright-core,
// against a running `dcr serve` at $DCR_URL (scripts/e2e.sh starts one).
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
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
  'critical', 'safe-bands', 'response', 'angular', 'mount-forces', 'verification',
  'verification-unbalanced',
];
// For work on the page itself: with DCR_E2E_WEB=path/to/web, the page's files come from
// that directory instead of the server's binary (the API is still the server's).
const WEB = process.env.DCR_E2E_WEB;
const DESKTOP = { width: 1360, height: 900 };
/** Names of this run's jobs carry it, so a server with older jobs does not confuse the search. */
const RUN = Date.now().toString(36);
const PHONE = { width: 390, height: 844 };

let profile;
let context;
let page;
const pageErrors = [];
/** Job ids by what the test submitted. */
const jobs = {};

/** Body rows of a result table: the row header, the cells' text and their numbers. */
async function tableRows(name) {
  return page.$$eval(`table[data-table="${name}"] tbody tr`, (rows) => rows.map((tr) => ({
    head: tr.querySelector('th') ? tr.querySelector('th').textContent : '',
    texts: [...tr.querySelectorAll('td')].map((td) => td.textContent),
    numbers: [...tr.querySelectorAll('td')].filter((td) => td.dataset.value !== undefined).map((td) => Number(td.dataset.value)),
  })));
}

async function jsonDocument() {
  return JSON.parse(await page.inputValue('#json'));
}

async function waitFinished(status, timeout = 90_000) {
  await page.waitForFunction(
    (want) => document.querySelector('#run-status').textContent === want,
    status,
    { timeout },
  );
}

/** Submits from the form and waits for the job to end in `status`; its id. */
async function submitAndWaitFinished(status, timeout = 90_000) {
  const previous = await page.textContent('#run-id');
  await page.click('#submit');
  await page.waitForFunction((old) => {
    const id = document.querySelector('#run-id').textContent;
    return id && id !== old;
  }, previous);
  await waitFinished(status, timeout);
  return (await page.textContent('#run-id')).split(' · ').pop();
}

async function plotsDone() {
  // The settled state, read in the same evaluation that sees it: a second read could
  // already see the redraw a resize starts ('loading').
  const settled = await page.waitForFunction(() => {
    const state = document.querySelector('#plots').dataset.state;
    return ['done', 'unavailable', 'error'].includes(state) && state;
  });
  return settled.jsonValue();
}

/** The text of a file the page offers when `selector` is clicked. */
async function downloaded(selector) {
  const [download] = await Promise.all([page.waitForEvent('download'), page.click(selector)]);
  return readFileSync(await download.path(), 'utf8');
}

async function resetForm() {
  await page.click('#reset');
  await page.waitForFunction(() => document.querySelector('#cw-rows').children.length === 4);
}

describe('portal page', () => {
  before(async () => {
    mkdirSync(SHOTS, { recursive: true });
    profile = mkdtempSync(join(tmpdir(), 'dcr-e2e-chromium-'));
    context = await chromium.launchPersistentContext(profile, {
      executablePath: CHROMIUM,
      headless: true,
      args: ARGS,
      viewport: DESKTOP,
      acceptDownloads: true,
    });
    page = context.pages()[0] || (await context.newPage());
    if (WEB) {
      const types = { html: 'text/html', js: 'text/javascript', css: 'text/css', svg: 'image/svg+xml' };
      await context.route((url) => url.pathname === '/' || url.pathname.startsWith('/portal/'), async (route) => {
        const { pathname } = new URL(route.request().url());
        const file = pathname === '/' ? 'index.html' : pathname.slice('/portal/'.length);
        const response = await route.fetch();
        const headers = { ...response.headers(), 'content-type': types[file.split('.').pop()] };
        delete headers.etag;
        await route.fulfill({ status: 200, headers, body: readFileSync(join(WEB, file)) });
      });
    }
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
    assert.equal(await page.locator('#mount-rows tr').count(), 4, 'one row per mount');
    assert.equal(await page.inputValue('[data-pointer="/counterweights/1/max_kg"]'), '10');
    assert.equal(await page.inputValue('[data-pointer="/speeds/cs/rpm"]'), '2000');
    assert.equal(await page.inputValue('[data-pointer="/engine/mounts/0/stiffness_n_per_mm/1"]'), '1900');
    for (const analysis of ['modal', 'frf', 'critical_speeds', 'response', 'verification']) {
      assert.ok(await page.isChecked(`[data-pointer="/analysis/${analysis}"]`), analysis);
    }
  });

  it('fits a phone: the page is as wide as the screen and Submit takes the tap', async () => {
    await page.setViewportSize(PHONE);
    const widths = await page.evaluate(() => ({
      doc: document.documentElement.scrollWidth, body: document.body.scrollWidth, view: window.innerWidth,
    }));
    assert.equal(widths.view, PHONE.width);
    assert.equal(widths.doc, PHONE.width, `document width ${widths.doc} on a ${PHONE.width} px screen`);
    assert.equal(widths.body, PHONE.width);
    await page.locator('#submit').scrollIntoViewIfNeeded();
    const hit = await page.$eval('#submit', (b) => {
      const r = b.getBoundingClientRect();
      const at = document.elementFromPoint(r.left + r.width / 2, r.top + r.height / 2);
      return { id: at && (at.closest('button') || at).id, width: r.width, height: r.height };
    });
    assert.equal(hit.id, 'submit', 'the centre of Submit is Submit');
    assert.ok(hit.height >= 40, `Submit is ${hit.height} px high`);
    await page.screenshot({ path: join(SHOTS, 'portal-phone.png'), fullPage: true });
  });

  it('submits a balance job from the form (phone width) and shows every table of the result', { timeout: 150_000 }, async () => {
    await page.check('[data-pointer="/balance/compare"]');
    assert.equal((await jsonDocument()).balance.compare, true, 'the form edits the JSON');
    await page.fill('[data-pointer="/name"]', 'e2e balance');
    jobs.balance = await submitAndWaitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="rms"]');
    assert.equal(await page.evaluate(() => document.documentElement.scrollWidth), PHONE.width, 'the result fits the phone too');
    await page.screenshot({ path: join(SHOTS, 'portal-phone-result.png'), fullPage: true });
    await page.setViewportSize(DESKTOP);
    for (const name of RESULT_TABLES) {
      const rows = await tableRows(name);
      assert.ok(rows.length > 0, `table ${name} has rows`);
      for (const row of rows) {
        if (name === 'objective' && row.head === 'Termination') continue;
        assert.ok(row.numbers.length > 0, `table ${name}, row ${row.head}: numbers`);
      }
    }
    const rms = await tableRows('rms');
    assert.equal(rms.length, 8, 'Fx Fy Fz F Tx Ty Tz T');
    assert.equal((await tableRows('modes')).length, 6, 'six modes');
    assert.equal((await tableRows('frf')).length, 6, 'Table 5 matches every mode');
    const fx = rms.find((r) => r.head.startsWith('Fx'));
    assert.match(fx.texts[2], /^fell (99\.\d\d|100\.00) %$/, `Fx fell on CS: ${fx.texts}`);
    // The moment rose with the default objective: said in words, with what it traded.
    const t = rms.find((r) => r.head.startsWith('T ('));
    assert.match(t.texts[5], /^rose \d+\.\d\d %$/, `|T| rose on VS: ${t.texts}`);
    assert.ok(!rms.some((r) => r.texts.some((x) => /^−?\d.*%$/.test(x) && !/^(fell|rose)/.test(x))), 'no bare percentage in Table 4');
    assert.match(await page.textContent('[data-note="trade"]'), /traded.*force fell.*moment rose/s);
    assert.equal(await page.locator('[data-note="trade"] button').count(), 1, 'a way to the trade-off view');
    // Noise is not a finding: Table 3 differences of forces balanced to rounding are ≈ 0.
    const cmp = await tableRows('comparison');
    const f = cmp.find((r) => r.head.startsWith('F ('));
    assert.ok(f.texts.includes('≈ 0'), `Table 3 |F|: ${f.texts}`);
    for (const row of cmp) for (const text of row.texts) {
      const pct = /^(−?[\d\u202f]+\.\d\d) %$/.exec(text);
      if (pct) assert.ok(Math.abs(Number(pct[1].replace(/\u202f/g, '').replace('−', '-'))) < 500, `Table 3 ${row.head}: ${text}`);
    }
    // The verification runs on the unbalanced excitation too, where it checks something;
    // on the balanced one, whose velocities are rounding noise, it shows ≈ 0.
    const unbalancedCheck = await tableRows('verification-unbalanced');
    assert.ok(unbalancedCheck[0].numbers[0] > 1, `time-domain RMS x, unbalanced: ${unbalancedCheck[0].numbers}`);
    assert.ok(Math.abs(unbalancedCheck[0].numbers[2]) < 1, `agreement within 1 %: ${unbalancedCheck[0].numbers}`);
    const balancedCheck = await tableRows('verification');
    assert.deepEqual(balancedCheck[0].texts, ['≈ 0', '≈ 0', '≈ 0'], 'noise, not a finding');
    // The response shows the angular velocity and the mount forces, not only translations.
    const angular = await tableRows('angular');
    assert.deepEqual(angular.map((r) => r.head), ['unbalanced', 'balanced', 'CS-balanced']);
    assert.ok(angular[0].numbers[2] > 0.1, `θz unbalanced ${angular[0].numbers}`);
    const mounts = await tableRows('mount-forces');
    assert.ok(mounts[0].numbers[0] > 1000, `mount 1 force unbalanced ${mounts[0].numbers}`);
    // The objective says what it is measured in.
    assert.match(await page.textContent('table[data-table="objective"] caption'), /ratio to the unbalanced/);
    assert.equal(await page.$eval('#run-progress', (p) => p.value), 1);
    const listed = page.locator('#job-list li.current .status');
    await listed.waitFor();
    assert.equal(await listed.textContent(), 'succeeded', `job ${jobs.balance} is listed as succeeded`);
    assert.equal(await page.textContent('#job-list li.current .name'), 'e2e balance');
    assert.match(await page.textContent('#job-list li.current .when'), /\d{4}/, 'the list shows the date');
    assert.equal(new URL(page.url()).searchParams.get('job'), jobs.balance, 'the address names the job');
  });

  it('shows every plot of the job, each downloadable as SVG', { timeout: 60_000 }, async () => {
    assert.equal(await plotsDone(), 'done', await page.textContent('#plots-note'));
    // The page redraws its plots 300 ms after a resize settles (the test went from phone
    // to desktop width just before): wait for that redraw, then check every image.
    // (An empty box is a redraw under way, not a pass.)
    await page.waitForFunction(() => document.querySelector('#plots').dataset.state === 'done'
      && document.querySelectorAll('#plots img').length > 0
      && [...document.querySelectorAll('#plots img')].every((img) =>
        img.complete && img.naturalWidth > 0 && Math.abs(img.naturalWidth - img.clientWidth) <= 40),
    null, { timeout: 15_000 }).catch(() => {});
    const images = await page.$$eval('#plots img', (imgs) => imgs.map((img) => ({
      name: img.dataset.plot, complete: img.complete, width: img.naturalWidth, shown: img.clientWidth,
    })));
    assert.ok(images.length > 0, 'the job has plots');
    for (const img of images) {
      assert.ok(img.complete && img.width > 0, `plot ${img.name} loaded`);
      assert.ok(Math.abs(img.width - img.shown) <= 40, `plot ${img.name} drawn at ${img.width} px, shown at ${img.shown} px`);
    }
    for (const name of ['angular_velocity', 'mount_forces']) assert.ok(images.some((i) => i.name === name), name);
    for (const name of ['forces', 'moments', 'campbell', 'modes']) {
      await page.locator(`figure:has(img[data-plot="${name}"])`).screenshot({ path: join(SHOTS, `plot-${name}.png`) });
    }
    const svg = await downloaded('a[data-svg="forces"]');
    const parsed = await page.evaluate((text) => {
      const doc = new DOMParser().parseFromString(text, 'image/svg+xml');
      return { root: doc.documentElement.nodeName, error: doc.querySelector('parsererror') !== null, lines: doc.querySelectorAll('polyline').length };
    }, svg);
    assert.deepEqual([parsed.root, parsed.error], ['svg', false]);
    assert.ok(parsed.lines > 0);
  });

  it('downloads the result as JSON and a table as CSV', async () => {
    const result = JSON.parse(await downloaded('#download-json'));
    assert.equal(result.kind, 'balance');
    assert.ok(result.rms.vs.F.reduction_pct > 90);
    const csv = (await downloaded('button[data-csv="rms"]')).trim().split('\n').map((l) => l.split(','));
    assert.deepEqual(csv[0].slice(0, 4), ['Component', 'Unbalanced', 'Balanced', 'Change']);
    assert.equal(csv.length, 9, 'a header and eight components');
    const fx = csv.find((row) => row[0].startsWith('Fx'));
    assert.ok(Math.abs(Number(fx[1]) - result.rms.cs.Fx.unbalanced) < 1e-9 * result.rms.cs.Fx.unbalanced, `the CSV has the raw number: ${fx}`);
    await page.screenshot({ path: join(SHOTS, 'portal.png'), fullPage: true });
  });

  it('keeps the form in step with edits to the JSON', async () => {
    const doc = await jsonDocument();
    doc.speeds.cs.rpm = 2500;
    doc.counterweights.pop();
    await page.fill('#json', JSON.stringify(doc, null, 2));
    assert.equal(await page.inputValue('[data-pointer="/speeds/cs/rpm"]'), '2500');
    assert.equal(await page.locator('#cw-rows tr').count(), 3);
    await resetForm();
  });

  it('checks the bounds before submitting and marks only the field edited', async () => {
    const posts = [];
    const record = (request) => {
      if (request.method() === 'POST' && new URL(request.url()).pathname === '/v1/jobs') posts.push(request.url());
    };
    page.on('request', record);
    await page.fill('[data-pointer="/counterweights/0/max_kg"]', '1');
    await page.fill('[data-pointer="/counterweights/0/min_kg"]', '5');
    await page.click('#submit');
    const min = page.locator('[data-pointer="/counterweights/0/min_kg"]');
    await page.waitForFunction(() => document.querySelector('[data-pointer="/counterweights/0/min_kg"]').getAttribute('aria-invalid') === 'true');
    const marked = await page.$$eval('[aria-invalid="true"]', (els) => els.map((e) => e.dataset.pointer));
    assert.deepEqual(marked, ['/counterweights/0/min_kg'], 'only the edited field');
    const note = await page.textContent('#cw-rows tr:first-child td:has([data-pointer="/counterweights/0/min_kg"]) .field-error');
    assert.match(note, /min ≤ initial ≤ max; here min 5 kg, initial 2 kg, max 1 kg/);
    assert.doesNotMatch(note, /_kg|<=/, 'no JSON-speak');
    await page.locator('fieldset:has(#cw-rows)').screenshot({ path: join(SHOTS, 'portal-errors.png') });
    assert.deepEqual(posts, [], 'nothing was sent');
    page.off('request', record);
    await min.fill('0.01');
    assert.equal(await min.getAttribute('aria-invalid'), null, 'editing clears the error');
    await resetForm();
  });

  it('marks exactly the field a 422 names, in words, and lists the rest under the JSON editor', { timeout: 60_000 }, async () => {
    const x = page.locator('[data-pointer="/engine/mounts/2/position_mm/0"]');
    await x.fill('5e7');
    const [response] = await Promise.all([
      page.waitForResponse((r) => r.request().method() === 'POST' && new URL(r.url()).pathname === '/v1/jobs'),
      page.click('#submit'),
    ]);
    assert.equal(response.status(), 422);
    await page.waitForSelector('[aria-invalid="true"]');
    const marked = await page.$$eval('[aria-invalid="true"]', (els) => els.map((e) => e.dataset.pointer));
    assert.deepEqual(marked, ['/engine/mounts/2/position_mm/0']);
    const note = await page.textContent('#mount-rows tr:nth-child(3) .field-error');
    assert.doesNotMatch(note, /<=|>=/, `in words: ${note}`);
    assert.ok(await page.isHidden('#banner'), 'a 422 is not a banner error');

    const doc = await jsonDocument();
    doc.engine.mounts[2].position_mm[0] = -400;
    doc.no_such_field = 1;
    await page.fill('#json', JSON.stringify(doc));
    assert.equal(await x.getAttribute('aria-invalid'), null, 'editing clears the old errors');
    await page.click('#submit');
    await page.locator('#json-errors li').first().waitFor();
    assert.match(await page.textContent('#json-errors'), /\/no_such_field.*unknown field/);
    await resetForm();
  });

  it('submits an analyze job from the form', { timeout: 120_000 }, async () => {
    await page.selectOption('[data-pointer="/kind"]', 'analyze');
    assert.equal((await jsonDocument()).kind, 'analyze');
    assert.ok(await page.isDisabled('#balance-group input[data-pointer="/balance/seed"]'), 'balancing settings are off');
    await page.fill('[data-pointer="/counterweights/0/mass_kg"]', '0.5');
    await page.fill('[data-pointer="/speeds/cs/rpm"]', '2500');
    await page.fill('[data-pointer="/name"]', `e2e analyze 2500 rpm ${RUN}`);
    // The block's centre of gravity, inertia and a mount's orientation from the form.
    await page.fill('[data-pointer="/engine/cog_mm/1"]', '5');
    await page.fill('[data-pointer="/engine/inertia_kg_mm2/zz"]', '65000000');
    await page.fill('[data-pointer="/engine/mounts/0/orientation_deg/2"]', '10');
    jobs.analyze = await submitAndWaitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="modes"]');
    const masses = await tableRows('counterweights');
    assert.equal(masses[0].numbers[0], 0.5);
    assert.equal(await page.locator('table[data-table="objective"]').count(), 0, 'no optimisation');
    const stored = await (await fetch(`${BASE}/v1/jobs/${jobs.analyze}/document`)).json();
    assert.equal(stored.engine.cog_mm[1], 5);
    assert.equal(stored.engine.inertia_kg_mm2.zz, 65000000);
    assert.equal(stored.engine.mounts[0].orientation_deg[2], 10);
    assert.equal(stored.trace_extrema, true, 'the portal asks for every peak of the traces');
  });

  it('restores a past job and its own inputs from its address after a reload', { timeout: 60_000 }, async () => {
    await resetForm();
    assert.equal(await page.inputValue('[data-pointer="/speeds/cs/rpm"]'), '2000', 'the form is back at the preset');
    await page.goto(`${BASE}/?job=${jobs.analyze}`);
    await page.reload();
    await page.waitForSelector('form[data-ready="true"]');
    await page.waitForSelector('#results:not([hidden]) table[data-table="modes"]');
    assert.equal(await page.inputValue('[data-pointer="/speeds/cs/rpm"]'), '2500', 'the job\'s own CS speed');
    assert.equal(await page.inputValue('[data-pointer="/kind"]'), 'analyze');
    assert.equal(await page.inputValue('[data-pointer="/counterweights/0/mass_kg"]'), '0.5');
    assert.equal(await page.inputValue('[data-pointer="/name"]'), `e2e analyze 2500 rpm ${RUN}`);
    assert.equal(await page.inputValue('[data-pointer="/engine/cog_mm/1"]'), '5');
    assert.equal(await page.inputValue('[data-pointer="/engine/mounts/0/orientation_deg/2"]'), '10');
    assert.match(await page.textContent('#shown-inputs'), new RegExp(`inputs of job .*${jobs.analyze.slice(0, 8)}`));
    assert.ok((await page.textContent('#run-id')).includes(jobs.analyze));
    // Clicking another job in the list shows its inputs and puts it in the address.
    await page.click(`#job-list li[data-id="${jobs.balance}"] button.job`);
    await page.waitForFunction((id) => new URL(window.location.href).searchParams.get('job') === id, jobs.balance);
    await page.waitForFunction(() => document.querySelector('[data-pointer="/speeds/cs/rpm"]').value === '2000');
    assert.equal(await page.inputValue('[data-pointer="/kind"]'), 'balance');
    assert.ok(await page.isChecked('[data-pointer="/balance/compare"]'));
  });

  it('finds jobs by name', async () => {
    await page.fill('#job-search', `analyze 2500 rpm ${RUN}`);
    await page.press('#job-search', 'Enter');
    await page.waitForFunction(() => document.querySelectorAll('#job-list li').length === 1);
    assert.equal(await page.getAttribute('#job-list li', 'data-id'), jobs.analyze);
    await page.fill('#job-search', '');
    await page.press('#job-search', 'Enter');
    await page.waitForFunction(() => document.querySelectorAll('#job-list li').length >= 2);
  });

  it('compares two jobs side by side', { timeout: 60_000 }, async () => {
    await page.check(`#job-list li[data-id="${jobs.balance}"] .pick-compare input`);
    await page.check(`#job-list li[data-id="${jobs.analyze}"] .pick-compare input`);
    await page.click('#compare-selected');
    await page.waitForSelector('#compare:not([hidden]) table[data-table="compare-rms"]');
    const rms = await page.$$eval('table[data-table="compare-rms"] tbody tr', (rows) => rows.length);
    assert.equal(rms, 16, 'eight components on each profile');
    // A force balanced to a residual against one that is not: a difference in N, not
    // billions of %.
    const diffs = await page.$$eval('table[data-table="compare-rms"] tbody tr', (rows) => rows.map((tr) => tr.lastElementChild.textContent));
    for (const d of diffs.filter((t) => t.endsWith(' %'))) {
      assert.ok(Math.abs(Number(d.replace(/[\u202f %]/g, '').replace('−', '-'))) < 1000, d);
    }
    assert.ok(diffs.some((d) => / N$/.test(d)), `a difference in N: ${diffs}`);
    const masses = await page.$$eval('table[data-table="compare-counterweights"] tbody tr', (rows) => rows.map((tr) => tr.querySelectorAll('td').length));
    assert.deepEqual(masses, [3, 3, 3, 3], 'A, B and their difference per counterweight');
    assert.equal(await page.locator('table[data-table="compare-modes"] tbody tr').count(), 6);
    const url = new URL(page.url());
    assert.equal(url.searchParams.get('compare').split(',').length, 2);
    await page.locator('#compare').screenshot({ path: join(SHOTS, 'portal-compare.png') });
    await page.click('#compare-close');
    assert.ok(await page.isHidden('#compare'));
  });

  it('submits a tradeoff job, shows its front and submits a point as an analyze job', { timeout: 150_000 }, async () => {
    await resetForm();
    await page.selectOption('[data-pointer="/kind"]', 'tradeoff');
    assert.ok(await page.isVisible('#tradeoff-group'));
    await page.fill('[data-pointer="/tradeoff/points"]', '7');
    const doc = await jsonDocument();
    assert.deepEqual(doc.tradeoff, { mode: 'vs', metric: 'rms', points: 7 });
    jobs.tradeoff = await submitAndWaitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="tradeoff"]');
    const front = await tableRows('tradeoff');
    assert.equal(front.length, 7);
    assert.ok(front.some((r) => /knee/.test(r.head)));
    await page.click('table[data-table="tradeoff"] tbody tr:nth-child(3)');
    await page.waitForSelector('table[data-table="tradeoff-design"]');
    assert.equal((await tableRows('tradeoff-design')).length, 4, 'the point\'s four counterweights');
    await page.screenshot({ path: join(SHOTS, 'portal-tradeoff.png'), fullPage: true });
    const point = (await tableRows('tradeoff-design')).map((r) => r.numbers[0]);
    await page.click('#tradeoff-point button.primary');
    await waitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="counterweights"]');
    const used = (await tableRows('counterweights')).map((r) => r.numbers[0]);
    assert.deepEqual(used, point, 'the analyze job runs the point\'s masses');
    assert.equal((await jsonDocument()).kind, 'analyze');
  });

  it('submits a mounts job and shows its variables, terms and both designs', { timeout: 150_000 }, async () => {
    await resetForm();
    await page.selectOption('[data-pointer="/kind"]', 'mounts');
    assert.ok(await page.isVisible('#mounts-group'));
    assert.equal(await page.locator('#var-rows tr').count(), 1, 'the example design variable');
    await page.fill('[data-pointer="/mounts_design/max_iters"]', '20');
    await page.fill('[data-pointer="/mounts_design/objective/transmitted_force/weight"]', '0.02');
    assert.equal((await jsonDocument()).mounts_design.objective.transmitted_force.weight, 0.02);
    jobs.mounts = await submitAndWaitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="mount-variables"]');
    assert.equal((await tableRows('mount-variables')).length, 1);
    assert.ok((await tableRows('mount-terms')).length >= 2, 'frequency window and transmitted force');
    for (const which of ['initial', 'optimised']) {
      assert.equal((await tableRows(`mount-modes-${which}`)).length, 6, `${which} modes`);
    }
    await page.screenshot({ path: join(SHOTS, 'portal-mounts.png'), fullPage: true });
  });

  it('sets the terms\' own settings from the form, checks them in words and restores them from the job\'s address', { timeout: 150_000 }, async () => {
    await resetForm();
    await page.selectOption('[data-pointer="/kind"]', 'mounts');
    const O = '/mounts_design/objective';
    const W = `${O}/frequency_windows/windows`;
    const field = (pointer) => `[data-pointer="${pointer}"]`;
    assert.equal(await page.inputValue(field(`${W}/0/dof`)), 'y', 'the example window');
    assert.ok(await page.isChecked('input[data-term="frequency_windows"]'));
    assert.ok(!(await page.isChecked('input[data-term="static_deflection"]')));
    await page.fill(field(`${W}/0/max_hz`), '42');
    await page.click('fieldset[data-term="frequency_windows"] button:has-text("Add window")');
    assert.equal(await page.locator('table[data-rows$="/windows"] tbody tr').count(), 2);
    await page.fill(field(`${W}/1/mode`), '1');
    assert.equal(await page.inputValue(field(`${W}/1/dof`)), '', 'a mode number clears the DOF');
    await page.fill(field(`${W}/1/min_hz`), '4');
    await page.fill(field(`${W}/1/max_hz`), '3');
    // Checked in the browser before anything is sent, on the field edited, in words.
    const posts = [];
    const record = (request) => {
      if (request.method() === 'POST' && new URL(request.url()).pathname === '/v1/jobs') posts.push(request.url());
    };
    page.on('request', record);
    await page.click('#submit');
    await page.waitForSelector(`${field(`${W}/1/max_hz`)}[aria-invalid="true"]`);
    const marked = await page.$$eval('[aria-invalid="true"]', (els) => els.map((e) => e.dataset.pointer));
    assert.deepEqual(marked, [`${W}/1/max_hz`]);
    assert.match(await page.textContent(`td:has(${field(`${W}/1/max_hz`)}) .field-error`),
      /Frequency window 2 must keep min < max; here min 4 Hz, max 3 Hz/);
    page.off('request', record);
    assert.deepEqual(posts, [], 'nothing was sent');
    await page.fill(field(`${W}/1/max_hz`), '25');
    // Two more terms ticked on and set; their settings start where a designer would.
    await page.check('input[data-term="static_deflection"]');
    assert.equal(await page.inputValue(field(`${O}/static_deflection/gravity_m_s2/1`)), '-9.81');
    await page.fill(field(`${O}/static_deflection/max_mm`), '8');
    await page.check('input[data-term="order_margin"]');
    await page.fill(field(`${O}/order_margin/orders`), '1, 2, 4');
    await page.fill(field(`${O}/order_margin/margin_pct`), '5');
    await page.fill(field(`${O}/order_margin/rpm_range/1`), '2500');
    await page.fill(field('/mounts_design/max_iters'), '5');
    await page.fill(field('/mounts_design/swarm_size'), '4');
    await page.fill(field('/name'), `e2e mounts terms ${RUN}`);
    const windows = [{ dof: 'y', min_hz: 30, max_hz: 42 }, { mode: 1, min_hz: 4, max_hz: 25 }];
    assert.deepEqual((await jsonDocument()).mounts_design.objective.frequency_windows.windows, windows);
    await page.locator('#mounts-group').screenshot({ path: join(SHOTS, 'portal-mount-terms.png') });
    jobs.terms = await submitAndWaitFinished('succeeded');

    const response = await fetch(`${BASE}/v1/jobs/${jobs.terms}/document`);
    assert.equal(response.status, 200);
    const objective = (await response.json()).mounts_design.objective;
    assert.deepEqual(objective.frequency_windows.windows, windows, 'the windows as the form set them');
    assert.equal(objective.static_deflection.max_mm, 8);
    assert.deepEqual(objective.static_deflection.gravity_m_s2, [0, -9.81, 0]);
    assert.deepEqual(objective.order_margin.orders, [1, 2, 4]);
    assert.equal(objective.order_margin.margin_pct, 5);
    assert.deepEqual(objective.order_margin.rpm_range, [1000, 2500]);
    await page.waitForSelector('#results:not([hidden]) table[data-table="mount-terms"]');
    assert.ok((await tableRows('mount-terms')).length >= 4, 'four terms in the result');

    await resetForm();
    assert.equal(await page.inputValue(field('/kind')), 'balance');
    await page.goto(`${BASE}/?job=${jobs.terms}`);
    await page.reload();
    await page.waitForSelector('form[data-ready="true"]');
    await page.waitForFunction((p) => document.querySelector(p) !== null, field(`${W}/1/mode`));
    assert.equal(await page.inputValue(field('/kind')), 'mounts');
    assert.equal(await page.inputValue(field(`${W}/0/dof`)), 'y');
    assert.equal(await page.inputValue(field(`${W}/0/max_hz`)), '42');
    assert.equal(await page.inputValue(field(`${W}/1/dof`)), '');
    assert.equal(await page.inputValue(field(`${W}/1/mode`)), '1');
    assert.equal(await page.inputValue(field(`${W}/1/min_hz`)), '4');
    assert.equal(await page.inputValue(field(`${W}/1/max_hz`)), '25');
    assert.ok(await page.isChecked('input[data-term="static_deflection"]'));
    assert.equal(await page.inputValue(field(`${O}/static_deflection/max_mm`)), '8');
    assert.equal(await page.inputValue(field(`${O}/static_deflection/gravity_m_s2/1`)), '-9.81');
    assert.equal(await page.inputValue(field(`${O}/order_margin/orders`)), '1, 2, 4');
    assert.equal(await page.inputValue(field(`${O}/order_margin/margin_pct`)), '5');
    assert.equal(await page.inputValue(field(`${O}/order_margin/rpm_range/1`)), '2500');
    assert.ok(!(await page.isChecked('input[data-term="decoupling"]')), 'a term the job did not use stays off');
  });

  it('edits the design variables in the form (a second one added with a mirrored tie), checks their bounds in words and restores the rows from the job\'s address', { timeout: 150_000 }, async () => {
    await resetForm();
    await page.selectOption('[data-pointer="/kind"]', 'mounts');
    const V = '/mounts_design/variables';
    const field = (pointer) => `[data-pointer="${pointer}"]`;
    const row = (i) => `#var-rows tr:nth-child(${i + 1})`;
    assert.equal(await page.locator('#var-rows tr').count(), 1, 'the example design variable');
    assert.equal(await page.inputValue(field(`${V}/0/pointer`)), '/engine/mounts/0/stiffness_n_per_mm/1');
    assert.equal(await page.inputValue(`${row(0)} ${field('/engine/mounts/0/stiffness_n_per_mm/1')}`), '1900', 'the initial value is the mount\'s');
    assert.equal(await page.locator(`${row(0)} .tie`).count(), 3, 'the example ties three mounts');
    // The fields offered are those the server accepts: every component of the four mounts;
    // a tie offers only fields of the variable's kind.
    const offered = await page.$$eval(`${field(`${V}/0/pointer`)} option`, (os) => os.map((o) => o.value));
    assert.equal(offered.length, 4 * 4 * 3);
    assert.ok(offered.every((p) => /^\/engine\/mounts\/[0-3]\/(position_mm|stiffness_n_per_mm|damping_n_s_per_mm|orientation_deg)\/[012]$/.test(p)), `${offered}`);
    const tieOffered = await page.$$eval(`${field(`${V}/0/tied/0/pointer`)} option`, (os) => os.map((o) => o.value));
    assert.equal(tieOffered.length, 4 * 3);
    assert.ok(tieOffered.every((p) => p.includes('/stiffness_n_per_mm/')), `${tieOffered}`);

    await page.click('#var-add');
    assert.equal(await page.locator('#var-rows tr').count(), 2);
    await page.selectOption(field(`${V}/1/pointer`), '/engine/mounts/0/position_mm/0');
    assert.equal(await page.inputValue(`${row(1)} ${field('/engine/mounts/0/position_mm/0')}`), '400');
    await page.fill(field(`${V}/1/min`), '300');
    await page.fill(field(`${V}/1/max`), '500');
    await page.click(`${row(1)} button:has-text("Add tied field")`);
    await page.click(`${row(1)} button:has-text("Add tied field")`);
    assert.equal(await page.inputValue(field(`${V}/1/tied/0/pointer`)), '/engine/mounts/1/position_mm/0');
    assert.equal(await page.inputValue(field(`${V}/1/tied/1/pointer`)), '/engine/mounts/2/position_mm/0');
    assert.equal(await page.inputValue(field(`${V}/1/tied/1/scale`)), '-1', 'a mount on the other side is mirrored');
    await page.click(`${row(1)} button[aria-label="remove tie 1 of design variable 2"]`);
    const second = { pointer: '/engine/mounts/0/position_mm/0', min: 300, max: 500, tied: [{ pointer: '/engine/mounts/2/position_mm/0', scale: -1 }] };
    assert.deepEqual((await jsonDocument()).mounts_design.variables[1], second);

    // min > max: caught in the browser, on the field edited, in words; nothing is sent.
    const posts = [];
    const record = (request) => {
      if (request.method() === 'POST' && new URL(request.url()).pathname === '/v1/jobs') posts.push(request.url());
    };
    page.on('request', record);
    await page.fill(field(`${V}/1/max`), '250');
    await page.click('#submit');
    await page.waitForSelector(`${field(`${V}/1/max`)}[aria-invalid="true"]`);
    const marked = await page.$$eval('[aria-invalid="true"]', (els) => els.map((e) => e.dataset.pointer));
    assert.deepEqual(marked, [`${V}/1/max`]);
    const note = await page.textContent(`td:has(${field(`${V}/1/max`)}) .field-error`);
    assert.match(note, /Design variable 2 must keep min ≤ initial ≤ max; here min 300 mm, initial 400 mm \(the value of mount 1 x \(mm\)\), max 250 mm/);
    page.off('request', record);
    assert.deepEqual(posts, [], 'nothing was sent');
    await page.fill(field(`${V}/1/max`), '500');
    assert.equal(await page.getAttribute(field(`${V}/1/max`), 'aria-invalid'), null, 'editing clears the error');

    await page.fill(field('/mounts_design/max_iters'), '5');
    await page.fill(field('/mounts_design/swarm_size'), '4');
    await page.fill(field('/name'), `e2e mounts variables ${RUN}`);
    await page.locator('#mounts-group').screenshot({ path: join(SHOTS, 'portal-mount-variables.png') });
    jobs.variables = await submitAndWaitFinished('succeeded');
    const response = await fetch(`${BASE}/v1/jobs/${jobs.variables}/document`);
    assert.equal(response.status, 200);
    const variables = (await response.json()).mounts_design.variables;
    assert.equal(variables.length, 2, 'both variables reach the document');
    assert.equal(variables[0].pointer, '/engine/mounts/0/stiffness_n_per_mm/1');
    assert.deepEqual(variables[0].tied.map((t) => t.pointer), [1, 2, 3].map((m) => `/engine/mounts/${m}/stiffness_n_per_mm/1`));
    assert.deepEqual(variables[1], second);
    await page.waitForSelector('#results:not([hidden]) table[data-table="mount-variables"]');
    assert.equal((await tableRows('mount-variables')).length, 2);

    await resetForm();
    await page.goto(`${BASE}/?job=${jobs.variables}`);
    await page.reload();
    await page.waitForSelector('form[data-ready="true"]');
    await page.waitForFunction((p) => document.querySelector(p) !== null, field(`${V}/1/tied/0/scale`));
    assert.equal(await page.locator('#var-rows tr').count(), 2);
    assert.equal(await page.inputValue(field(`${V}/0/pointer`)), '/engine/mounts/0/stiffness_n_per_mm/1');
    assert.equal(await page.locator(`${row(0)} .tie`).count(), 3);
    assert.equal(await page.inputValue(field(`${V}/1/pointer`)), '/engine/mounts/0/position_mm/0');
    assert.equal(await page.inputValue(field(`${V}/1/min`)), '300');
    assert.equal(await page.inputValue(`${row(1)} ${field('/engine/mounts/0/position_mm/0')}`), '400');
    assert.equal(await page.inputValue(field(`${V}/1/max`)), '500');
    assert.equal(await page.inputValue(field(`${V}/1/tied/0/pointer`)), '/engine/mounts/2/position_mm/0');
    assert.equal(await page.inputValue(field(`${V}/1/tied/0/scale`)), '-1');
  });

  it('pages through the job list beyond twenty', { timeout: 60_000 }, async () => {
    const quick = { preset: 'paper', analysis: false, sample_rate_hz: 2000, name: 'paging' };
    await Promise.all(Array.from({ length: 21 }, () => fetch(`${BASE}/v1/jobs`, {
      method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(quick),
    })));
    await page.click('#jobs-refresh');
    await page.waitForFunction(() => document.querySelectorAll('#job-list li').length === 20);
    assert.ok(await page.isVisible('#jobs-more'));
    await page.click('#jobs-more');
    await page.waitForFunction(() => document.querySelectorAll('#job-list li').length > 20);
    const ids = await page.$$eval('#job-list li', (lis) => lis.map((li) => li.dataset.id));
    assert.equal(new Set(ids).size, ids.length, 'no job twice');
    assert.ok(ids.includes(jobs.balance), 'the oldest jobs are on the second page');
  });

  it('follows a long job live with a time estimate and cancels it', { timeout: 90_000 }, async () => {
    await resetForm();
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
    await page.waitForFunction(() => /about .* left/.test(document.querySelector('#run-detail').textContent), null, { timeout: 30_000 });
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
    await resetForm();
    await page.uncheck('[data-pointer="/analysis/response"]');
    assert.equal((await jsonDocument()).analysis.response, false);
    await submitAndWaitFinished('succeeded');
    await page.waitForSelector('#results:not([hidden]) table[data-table="modes"]');
    assert.equal(await page.locator('table[data-table="response"]').count(), 0, 'the switched-off analysis has no table');
    await plotsDone();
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
