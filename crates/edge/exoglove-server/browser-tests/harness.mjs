// Test harness: starts the dashboard server and the system's headless Chromium.
//
// The server is, by default, the exoglove-server example `synthetic` (a
// synthetic moving hand and a mock calibration); scripts/browser-tests builds
// it and passes its path in EXOGLOVE_SYNTHETIC_BIN. To run the same tests
// against another server (e.g. `exoglove run --device sim`), set
// EXOGLOVE_SERVER_CMD to a shell command that starts it on the port given in
// $PORT and prints the dashboard's http:// address (it runs from the
// repository's root); tests that need the synthetic server's stdin commands
// are then skipped.
import { spawn, spawnSync, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const HERE = path.dirname(fileURLToPath(import.meta.url));
export const ROOT = path.resolve(HERE, '../../../..');
export const ARTIFACTS = process.env.EXOGLOVE_ARTIFACTS || path.join(ROOT, 'artifacts', 'browser-tests');
const TARGET = process.env.CARGO_TARGET_DIR ? path.resolve(ROOT, process.env.CARGO_TARGET_DIR) : path.join(ROOT, 'target');
export const SYNTHETIC_BIN = process.env.EXOGLOVE_SYNTHETIC_BIN || path.join(TARGET, 'debug', 'examples', 'synthetic');
/** The exoglove CLI, whose `exoglove model` is the reference for the page's design figures. */
export const CLI_BIN = process.env.EXOGLOVE_CLI_BIN || path.join(TARGET, 'debug', 'exoglove');
export const EXTERNAL_CMD = process.env.EXOGLOVE_SERVER_CMD || '';
export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

// The flags that work on this kind of machine (see the project's machine notes):
// no sandbox as root, no GPU, and no background traffic to a closed network.
const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
];

export async function freePort() {
  return new Promise((resolve, reject) => {
    const srv = net.createServer();
    srv.once('error', reject);
    srv.listen(0, '127.0.0.1', () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

/**
 * Starts a dashboard server on 127.0.0.1:port; resolves when it prints its URL.
 * `cmd`, when given, is the shell command to start instead (as EXOGLOVE_SERVER_CMD).
 */
export async function startServer(port, cmd) {
  const p = port || (await freePort());
  const external = cmd || EXTERNAL_CMD;
  const proc = external
    // Run from the repository's root, so the command may name target/debug/exoglove.
    ? spawn('sh', ['-c', external], { cwd: ROOT, env: { ...process.env, PORT: String(p) }, stdio: ['pipe', 'pipe', 'pipe'], detached: true })
    : spawn(SYNTHETIC_BIN, ['--bind', '127.0.0.1:' + p], { stdio: ['pipe', 'pipe', 'pipe'], detached: true });
  let log = '';
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error('server did not print its URL in 60 s; output:\n' + log)), 60000);
    const onData = (chunk) => {
      log += chunk.toString();
      const m = log.match(/http:\/\/[0-9.:a-z\[\]]+\/?/i);
      if (m) { clearTimeout(timer); resolve(m[0].endsWith('/') ? m[0] : m[0] + '/'); }
    };
    proc.stdout.on('data', onData);
    proc.stderr.on('data', onData);
    proc.once('exit', (code) => { clearTimeout(timer); reject(new Error('server exited with ' + code + ' before listening:\n' + log)); });
    proc.once('error', (e) => { clearTimeout(timer); reject(e); });
  });
  proc.removeAllListeners('exit');
  // Settles when the server exits: a test can fail at once with the
  // server's output instead of waiting for a page that no longer updates.
  const exited = new Promise((resolve) => proc.once('exit', (code, signal) => resolve({ code, signal })));
  return {
    url,
    port: p,
    proc,
    exited,
    log: () => log,
    /** Sends a command line to the synthetic server (disconnect, connect). */
    send(cmd) { proc.stdin.write(cmd + '\n'); },
    async stop() {
      if (proc.exitCode !== null || proc.signalCode !== null) return;
      const gone = new Promise((r) => proc.once('exit', r));
      try { process.kill(-proc.pid, 'SIGTERM'); } catch (e) { proc.kill('SIGTERM'); }
      const t = setTimeout(() => { try { process.kill(-proc.pid, 'SIGKILL'); } catch (e) { /* gone */ } }, 3000);
      await gone;
      clearTimeout(t);
    },
  };
}

export async function launchBrowser() {
  return chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
}

/** A fresh page that records console errors and uncaught exceptions. */
export async function newPage(browser) {
  const context = await browser.newContext({ viewport: { width: 1440, height: 1000 }, deviceScaleFactor: 1 });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push('pageerror: ' + e.message));
  page.on('console', (m) => {
    // A refused WebSocket while the server is down is expected in the restart test.
    // So is a pipeline's 422 refusal to pause force feedback for the wizard (the page says so itself).
    const refusedPause = / 422 /.test(m.text()) && /\/api\/force\/pause$/.test(m.location().url || '');
    if (m.type() === 'error' && !/WebSocket|ERR_CONNECTION_REFUSED/.test(m.text()) && !refusedPause) errors.push('console: ' + m.text() + ' (' + (m.location().url || '') + ')');
  });
  return { context, page, errors };
}

export async function screenshotPath(name) {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  return path.join(ARTIFACTS, name + '.png');
}

export async function screenshot(page, name) {
  const file = await screenshotPath(name);
  await page.screenshot({ path: file, fullPage: true });
  return file;
}

/** Rust's linkage points (exoglove_core) for the default glove, for comparison with the page's JS. */
export function linkageGolden() {
  return JSON.parse(execFileSync(SYNTHETIC_BIN, ['--print-linkage-golden'], { encoding: 'utf8' }));
}

/** Builds the exoglove CLI (`cargo build -p exoglove-cli`) when its binary is missing. */
export function ensureCli() {
  if (fs.existsSync(CLI_BIN)) return CLI_BIN;
  execFileSync('cargo', ['build', '-q', '-p', 'exoglove-cli'], { cwd: ROOT, stdio: 'inherit' });
  if (!fs.existsSync(CLI_BIN)) throw new Error('cargo build -p exoglove-cli did not produce ' + CLI_BIN);
  return CLI_BIN;
}

/**
 * Runs `exoglove model --l1 L1 --h H1,H2,H3,H4 ...extra` (Rust's JointModel):
 * {status, json (parsed stdout when it succeeded), stderr}.
 */
export function exogloveModel(l1Mm, hMm, extra) {
  const r = spawnSync(ensureCli(), ['model', '--l1', String(l1Mm), '--h', hMm.join(','), ...extra, '--json'], { encoding: 'utf8' });
  if (r.error) throw r.error;
  return { status: r.status, json: r.status === 0 ? JSON.parse(r.stdout) : null, stderr: r.stderr };
}
