// The page of cats serve in a real browser: Debian's chromium driven by playwright-core (from
// web/node_modules; its own browser download is never used). Loads the page at 1280×800, moves
// the PID kp slider, runs, and checks that the max |e| the page reports is the one `cats run`
// writes for the same scenario and gain; types an invalid value and checks the loader's message
// beside the field; runs the paper comparison and saves a screenshot.
// Usage: node serve_page.mjs CATS SOURCE_DIR SCREENSHOT.png   (exit 77: no chromium or playwright-core)
import { spawn, execFileSync } from "node:child_process";
import { createRequire } from "node:module";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";

const [catsArg, source, screenshot] = process.argv.slice(2);
const cats = path.resolve(catsArg);
const chromiumPath = "/usr/bin/chromium";
const require = createRequire(path.join(source, "web", "package.json"));
let chromium;
try {
  ({ chromium } = require("playwright-core"));
} catch {
  console.log("SKIP: web/node_modules/playwright-core is missing (scripts/setup.sh runs npm ci in web/)");
  process.exit(77);
}
if (!fs.existsSync(chromiumPath)) {
  console.log(`SKIP: ${chromiumPath} is missing (Debian's chromium)`);
  process.exit(77);
}

// Polls an async predicate every 100 ms (the page's Content-Security-Policy forbids the eval that
// page.waitForFunction needs; the test keeps it strict).
async function until(what, pred, timeout_ms) {
  const end = Date.now() + timeout_ms;
  while (Date.now() < end) {
    if (await pred()) return;
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`timed out waiting for ${what}`);
}

function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
}

// cats serve on a free port; the port from its first line.
const server = spawn(cats, ["serve", "--port", "0", "--scenarios", path.join(source, "scenarios")], { stdio: ["ignore", "pipe", "inherit"] });
const port = await new Promise((resolve, reject) => {
  let text = "";
  server.stdout.on("data", (d) => {
    text += d;
    const m = text.match(/127\.0\.0\.1:(\d+)/);
    if (m) resolve(Number(m[1]));
  });
  server.on("exit", (code) => reject(new Error(`cats serve exited with ${code}`)));
  setTimeout(() => reject(new Error("cats serve did not start")), 20000).unref();
});

const browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: ["--no-sandbox"] });
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  // Every failed request but the one the test provokes (the form's check of kp = -1: 400).
  page.on("response", (r) => {
    if (r.status() >= 400 && !(r.status() === 400 && r.url().endsWith("/api/scenario"))) errors.push(`${r.status()} ${r.url()}`);
  });
  await page.goto(`http://127.0.0.1:${port}/`);
  await page.waitForSelector("body[data-ready='1']", { timeout: 20000 });

  // Move the kp slider (the form made from the registry has one per gain of pid).
  const slider = page.locator("[id='g-pid.kp_v_per_m-slider']");
  await slider.fill("700");
  await slider.dispatchEvent("change");
  const kp = await page.locator("[id='g-pid.kp_v_per_m-value']").inputValue();
  if (!(Number(kp) > 2000)) fail(`the slider at 700/1000 of its log scale should be above the scenario's 2000, got ${kp}`);

  const t0 = Date.now();
  await page.click("#run");
  const cell = page.locator("#runs tbody tr:last-child td[data-metric='max_abs_error_m']");
  await cell.waitFor({ timeout: 60000 });
  const pageMaxE = Number(await cell.getAttribute("data-value"));
  const plotted = Number(await page.locator("#message").getAttribute("data-plotted-s"));
  console.log(`page: kp = ${kp}, max |e| = ${pageMaxE} m, run to plotted figures ${plotted.toFixed(3)} s (page clock), ${((Date.now() - t0) / 1000).toFixed(3)} s (test clock)`);
  const figures = await page.locator("#figures .uplot").count();
  if (figures < 6) fail(`expected the paper's figures and e(t) drawn (≥ 6 charts for pid), got ${figures}`);

  const out = fs.mkdtempSync(path.join(os.tmpdir(), "cats-serve-browser-"));
  execFileSync(cats, ["run", "paper.toml", "--set", `pid.kp_v_per_m=${kp}`, "--out", path.join(out, "run")],
               { cwd: path.join(source, "scenarios"), stdio: "ignore" });
  const cli = JSON.parse(fs.readFileSync(path.join(out, "run", "metrics.json"), "utf8"));
  fs.rmSync(out, { recursive: true, force: true });
  if (pageMaxE !== cli.max_abs_error_m) fail(`the page reports max |e| = ${pageMaxE}, cats run gives ${cli.max_abs_error_m}`);
  else console.log(`cats run paper.toml --set pid.kp_v_per_m=${kp}: max_abs_error_m = ${cli.max_abs_error_m} (equal)`);

  // An invalid gain: the loader's message beside its field.
  const value = page.locator("[id='g-pid.kp_v_per_m-value']");
  await value.fill("-1");
  await value.press("Enter");
  await value.dispatchEvent("change");
  const err = page.locator(".gain[data-path='pid.kp_v_per_m'] .err");
  await until("the message beside kp", async () => (await err.textContent()) !== "", 10000);
  const text = await err.textContent();
  if (!text.includes("pid.kp_v_per_m: expected a finite number >= 0")) fail(`unexpected message beside the field: ${text}`);

  // The paper's comparison (pid, dobapc) with the scenario as shipped, and its screenshot.
  await page.selectOption("#scenario", "paper.toml");
  await until("the form of paper.toml again", async () => (await err.textContent()) === "", 10000);
  const c0 = Date.now();
  await page.click("#compare");
  await until("the comparison", async () => (await page.locator("#runs tbody td:nth-child(2)", { hasText: /^dobapc/ }).count()) > 0 &&
                                               !(await page.locator("#run").isDisabled()), 120000);
  console.log(`page: paper comparison (pid, dobapc) run and plotted in ${((Date.now() - c0) / 1000).toFixed(3)} s`);
  const rows = await page.locator("#runs tbody tr").count();
  if (rows < 2) fail(`expected pid and dobapc in the runs table, got ${rows} rows`);
  if (screenshot) {
    await page.screenshot({ path: screenshot });
    console.log(`screenshot: ${screenshot} (${fs.statSync(screenshot).size} bytes)`);
  }
  if (errors.length) fail(`errors in the page: ${errors.join("; ")}`);
} finally {
  await browser.close();
  const exited = new Promise((resolve) => server.on("exit", (code, signal) => resolve(code ?? signal)));
  server.kill("SIGTERM");
  const code = await exited;
  if (code !== 0) fail(`cats serve exited with ${code} on SIGTERM`);
}
if (!process.exitCode) console.log("serve_page: all checks passed");
