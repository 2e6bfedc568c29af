// Open a URL in Debian's headless Chromium through playwright-core, wait, and
// save a screenshot. Prints one JSON line: page errors, console errors, body text.
// Usage: node screenshot.mjs URL OUT.png WAIT_MS
import { chromium } from 'playwright-core';

const [url, out, waitMs = '8000'] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: [
    '--no-sandbox',
    '--no-first-run',
    '--disable-background-networking',
    '--disable-component-update',
    '--disable-sync',
    '--disable-quic',
    // nothing leaves the machine: every host but 127.0.0.1 is unresolvable
    '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1',
  ],
});
const pageErrors = [];
const consoleErrors = [];
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  await page.goto(url, { waitUntil: 'load', timeout: 60000 });
  await page.waitForTimeout(Number(waitMs));
  await page.screenshot({ path: out });
  const text = await page.evaluate(() => document.body ? document.body.innerText : '');
  console.log(JSON.stringify({ pageErrors, consoleErrors, text }));
} finally {
  await browser.close();
}
