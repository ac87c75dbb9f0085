// Screenshot of a page in headless Chromium after it has run for a while, through the DevTools
// protocol (docs/recording.md: the live view picture). usage:
//   node screenshot.mjs URL OUT.png [SECONDS] [WIDTHxHEIGHT]
import { spawn } from "node:child_process";
import { mkdtempSync, writeFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import WebSocket from "ws";

const [url, out, seconds = "6", size = "800x760"] = process.argv.slice(2);
const profile = mkdtempSync(path.join(tmpdir(), "trackpick-shot-"));
const browser = spawn("chromium", ["--headless=new", "--no-sandbox", "--disable-gpu",
  "--remote-debugging-port=0", `--user-data-dir=${profile}`,
  `--window-size=${size.replace("x", ",")}`, url], { stdio: ["ignore", "ignore", "pipe"] });
const port = await new Promise((resolve, reject) => {
  let text = "";
  browser.stderr.on("data", (d) => {
    text += d.toString();
    const m = text.match(/DevTools listening on ws:\/\/127\.0\.0\.1:(\d+)\//);
    if (m) resolve(m[1]);
  });
  browser.on("exit", () => reject(new Error("chromium exited: " + text)));
});
await new Promise((r) => setTimeout(r, Number(seconds) * 1000));
const pages = await (await fetch(`http://127.0.0.1:${port}/json/list`)).json();
const page = pages.find((p) => p.type === "page");
const ws = new WebSocket(page.webSocketDebuggerUrl);
await new Promise((r) => ws.on("open", r));
ws.send(JSON.stringify({ id: 1, method: "Page.captureScreenshot", params: { format: "png" } }));
const reply = await new Promise((r) => ws.on("message", (m) => r(JSON.parse(m.toString()))));
writeFileSync(out, Buffer.from(reply.result.data, "base64"));
ws.close();
browser.kill();
rmSync(profile, { recursive: true, force: true });
console.log(`${out}: screenshot of ${url} after ${seconds} s`);
