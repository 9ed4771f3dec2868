#!/usr/bin/env node
// Renders a local HTML page (walkerctl report's session report, issue 23) in headless Debian
// Chromium through playwright-core, checks it, and writes a full-page PNG.
//
// Usage: render_page.mjs PAGE.html OUT.png --sections id1,id2,... [--width PX] [--height PX]
//                        [--self-contained] [--timeout MS]
// Checks: no request other than file: and data: is attempted (each one is blocked and named;
// with --self-contained a file: request for anything but the page itself fails too); the page
// loads; every listed id exists and is visible; every <img> is complete with naturalWidth > 0;
// every outermost inline <svg> has a nonzero bounding box; no uncaught script error.
// Prints a JSON summary on stdout. Exit 0: all good; 1: something missing or failed (one line
// each on stderr); 2: bad usage.

import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { pathToFileURL } from "node:url";
import { chromium } from "playwright-core";

const USAGE =
  "usage: render_page.mjs PAGE.html OUT.png --sections id1,id2,... [--width PX] [--height PX] " +
  "[--self-contained] [--timeout MS]";
const CHROMIUM = "/usr/bin/chromium";
// docs: /work/.library/env/machines/cpp.md — without the background-networking flags Chromium
// tries Google's hosts at every start.
const FLAGS = [
  "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
];

function usage(msg) {
  process.stderr.write(`render_page: ${msg}\n${USAGE}\n`);
  process.exit(2);
}

function parseArgs(argv) {
  const o = { page: null, png: null, sections: null, width: 1280, height: 800, selfContained: false, timeout: 30000 };
  const pos = [];
  const int = (name, v) => {
    if (v === undefined || !/^\d+$/.test(v) || Number(v) === 0) usage(`${name} needs a positive integer`);
    return Number(v);
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--sections") {
      const v = argv[++i];
      if (v === undefined) usage("--sections needs a comma-separated list of element ids");
      o.sections = v.split(",").map((s) => s.trim()).filter(Boolean);
    } else if (a === "--width") o.width = int(a, argv[++i]);
    else if (a === "--height") o.height = int(a, argv[++i]);
    else if (a === "--timeout") o.timeout = int(a, argv[++i]);
    else if (a === "--self-contained") o.selfContained = true;
    else if (a === "-h" || a === "--help") {
      process.stdout.write(USAGE + "\n");
      process.exit(0);
    } else if (a.startsWith("-")) usage(`unknown option ${a}`);
    else pos.push(a);
  }
  if (pos.length !== 2) usage("need PAGE.html and OUT.png");
  if (o.sections === null) usage("--sections is required");
  [o.page, o.png] = pos;
  if (!fs.existsSync(o.page) || !fs.statSync(o.page).isFile()) usage(`no such page: ${o.page}`);
  if (!fs.existsSync(CHROMIUM)) usage(`${CHROMIUM} not found (tools/install-deps.sh installs Debian's chromium)`);
  return o;
}

const short = (u) => (u.length > 100 ? `${u.slice(0, 97)}...` : u);

async function main() {
  const opt = parseArgs(process.argv.slice(2));
  const pageUrl = pathToFileURL(path.resolve(opt.page)).href;
  const failures = [];
  const blocked = new Set();
  const failedRequests = [];
  const fileRequests = [];
  const pageErrors = [];
  const consoleErrors = [];

  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "render_page-"));
  let context;
  try {
    context = await chromium.launchPersistentContext(userDataDir, {
      executablePath: CHROMIUM,
      headless: true,
      args: FLAGS,
      viewport: { width: opt.width, height: opt.height },
      offline: true,
      serviceWorkers: "block",
      timeout: opt.timeout,
    });
  } catch (e) {
    fs.rmSync(userDataDir, { recursive: true, force: true });
    process.stderr.write(`render_page: cannot start ${CHROMIUM}: ${e.message}\n`);
    process.exit(1);
  }
  let summary;
  try {
    // Every request the page makes goes through here; only file: and data: may proceed.
    await context.route("**/*", (route) => {
      const u = route.request().url();
      const scheme = u.slice(0, u.indexOf(":") + 1).toLowerCase();
      if (scheme === "file:" || scheme === "data:") {
        if (scheme === "file:" && u.split("#")[0] !== pageUrl) fileRequests.push(u);
        return route.continue();
      }
      blocked.add(u);
      return route.abort("blockedbyclient");
    });
    context.on("request", (r) => {
      const u = r.url();
      const scheme = u.slice(0, u.indexOf(":") + 1).toLowerCase();
      if (scheme !== "file:" && scheme !== "data:") blocked.add(u);
    });
    context.on("requestfailed", (r) => {
      const u = r.url();
      if (!blocked.has(u)) failedRequests.push(`${short(u)} (${r.failure()?.errorText ?? "failed"})`);
    });
    const page = context.pages()[0] ?? (await context.newPage());
    page.on("websocket", (ws) => blocked.add(ws.url()));
    page.on("pageerror", (e) => pageErrors.push(e.message));
    page.on("console", (m) => {
      if (m.type() === "error") consoleErrors.push(m.text());
    });

    const resp = await page.goto(pageUrl, { waitUntil: "load", timeout: opt.timeout });
    if (resp && !resp.ok()) failures.push(`the page itself: status ${resp.status()}`);
    // Images decoded (an <img loading=lazy> below the fold would not have loaded at "load").
    await page.evaluate(async () => {
      await document.fonts.ready;
      await Promise.all([...document.images].map((im) => (im.complete ? null : im.decode().catch(() => null))));
    });

    const state = await page.evaluate((ids) => {
      const visible = (el) => {
        const r = el.getBoundingClientRect();
        const cv = typeof el.checkVisibility === "function"
          ? el.checkVisibility({ checkOpacity: true, checkVisibilityCSS: true }) : true;
        return cv && r.width > 0 && r.height > 0;
      };
      const sections = ids.map((id) => {
        const el = document.getElementById(id);
        return { id, found: !!el, visible: !!el && visible(el) };
      });
      const images = [...document.images].map((im, i) => ({
        index: i,
        id: im.id || null,
        alt: im.alt || null,
        src: im.currentSrc || im.src || im.getAttribute("src") || "",
        complete: im.complete,
        naturalWidth: im.naturalWidth,
        naturalHeight: im.naturalHeight,
      }));
      const svgs = [...document.querySelectorAll("svg")]
        .filter((s) => !s.parentElement || !s.parentElement.closest("svg"))
        .map((s, i) => {
          const r = s.getBoundingClientRect();
          return { index: i, id: s.id || null, width: r.width, height: r.height };
        });
      return {
        title: document.title,
        sections,
        images,
        svgs,
        height: Math.max(document.documentElement.scrollHeight, document.body ? document.body.scrollHeight : 0),
      };
    }, opt.sections);

    await page.screenshot({ path: opt.png, fullPage: true, timeout: opt.timeout });

    for (const s of state.sections) {
      if (!s.found) failures.push(`section #${s.id}: no element with this id`);
      else if (!s.visible) failures.push(`section #${s.id}: not visible (hidden or zero-sized)`);
    }
    const failedImages = state.images.filter((im) => !im.complete || !(im.naturalWidth > 0));
    for (const im of failedImages) {
      failures.push(`image ${im.index}${im.id ? ` #${im.id}` : ""}${im.alt ? ` (alt "${im.alt}")` : ""}: failed to load, src ${short(im.src)}`);
    }
    const emptySvgs = state.svgs.filter((s) => !(s.width > 0 && s.height > 0));
    for (const s of emptySvgs) failures.push(`inline svg ${s.index}${s.id ? ` #${s.id}` : ""}: empty bounding box (${s.width}x${s.height})`);
    for (const u of blocked) failures.push(`network request blocked: ${short(u)}`);
    for (const f of failedRequests) failures.push(`request failed: ${f}`);
    if (opt.selfContained) for (const u of fileRequests) failures.push(`not self-contained: loads ${short(u)}`);
    for (const e of pageErrors) failures.push(`script error: ${e}`);

    summary = {
      page: opt.page,
      png: opt.png,
      ok: failures.length === 0,
      title: state.title,
      sections_found: state.sections.filter((s) => s.found && s.visible).map((s) => s.id),
      sections_missing: state.sections.filter((s) => !s.found).map((s) => s.id),
      sections_hidden: state.sections.filter((s) => s.found && !s.visible).map((s) => s.id),
      images: state.images.length,
      failed_images: failedImages.map((im) => ({ index: im.index, id: im.id, alt: im.alt, src: short(im.src) })),
      svgs: state.svgs.length,
      empty_svgs: emptySvgs.map((s) => s.index),
      blocked_requests: [...blocked].map(short),
      failed_requests: failedRequests,
      file_requests: fileRequests.map(short),
      page_errors: pageErrors,
      console_errors: consoleErrors,
      page_height: state.height,
      viewport_width: opt.width,
      failures,
    };
  } catch (e) {
    failures.push(`rendering failed: ${e.message.split("\n")[0]}`);
    summary = { page: opt.page, png: opt.png, ok: false, failures, blocked_requests: [...blocked], page_errors: pageErrors };
  } finally {
    await context.close().catch(() => {});
    fs.rmSync(userDataDir, { recursive: true, force: true });
  }
  process.stdout.write(JSON.stringify(summary, null, 2) + "\n");
  for (const f of failures) process.stderr.write(`render_page: ${opt.page}: ${f}\n`);
  process.exitCode = failures.length === 0 ? 0 : 1;
}

main().catch((e) => {
  process.stderr.write(`render_page: internal error: ${e.stack ?? e}\n`);
  process.exit(1);
});
