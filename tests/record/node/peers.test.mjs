// Independent peers against trackpick: a Foxglove WebSocket client (@foxglove/ws-protocol)
// watches a 2-part run live while a second client stalls; then an MCAP reader (@mcap/core, zstd
// by fzstd) validates that run's recording against the run's own control log and summary; a
// second run of the same seed without the live view shows the run is unaffected by it.
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { readFileSync, existsSync } from "node:fs";
import path from "node:path";
import WebSocket from "ws";
import wsProtocol from "@foxglove/ws-protocol"; // CommonJS

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress } from "fzstd";

const { FoxgloveClient } = wsProtocol;

const trackpick = process.env.TRACKPICK;
const work = process.env.WORK;
const RATE_HZ = 50; // --record-rate of the runs
const PARTS = 2;
const SEED = 1;
const liveDir = path.join(work, "live");
const plainDir = path.join(work, "plain");

// the camera, detection and part channels and the schema each carries
const CELL_SCHEMAS = {
  "/kinect/rgb": "foxglove.CompressedImage",
  "/kinect/depth": "foxglove.RawImage",
  "/kinect/calibration": "foxglove.CameraCalibration",
  "/webcam/image": "foxglove.CompressedImage",
  "/webcam/calibration": "foxglove.CameraCalibration",
  "/tf_cameras": "foxglove.FrameTransforms",
  "/kinect/detections": "trackpick.Detections",
  "/kinect/annotations": "foxglove.ImageAnnotations",
  "/detections/scene": "foxglove.SceneUpdate",
  "/webcam/sightings": "trackpick.WebcamSighting",
  "/webcam/annotations": "foxglove.ImageAnnotations",
  "/grasp/verdict": "trackpick.GraspVerdict",
  "/parts/state": "trackpick.PartState",
  "/kinect/localizations": "trackpick.Localizations",
  "/tracking/interception": "trackpick.Interception",
  "/tracking/scene": "foxglove.SceneUpdate",
};
const EXPECTED_TOPICS = [
  "/joint_states", "/joint_commands", "/tool_pose", "/tf", "/control/status",
  "/scene", "/tf_parts", "/events", "/parts/outcome", ...Object.keys(CELL_SCHEMAS),
];
// the webcam's tracking looks are eye in hand's, the Kinect's tracking localizations eye to
// hand's, the interceptions both tracking scenarios': none in the static run
const MAY_BE_EMPTY = new Set(["/webcam/sightings", "/webcam/annotations", "/kinect/localizations",
  "/tracking/interception", "/tracking/scene"]);
// "recording: kinect N frames grabbed, M recorded; webcam A grabbed, B recorded" of the run
const frames = {};

// the required top-level properties of a JSON schema hold in a message
function checkAgainstSchema(topic, schemaText, message) {
  const schema = JSON.parse(schemaText);
  assert.equal(schema.type, "object", `${topic}: schema is not an object schema`);
  assert.equal(typeof message, "object", `${topic}: message is not a JSON object`);
  for (const key of schema.required ?? []) {
    assert.ok(key in message, `${topic}: message lacks required "${key}"`);
    const t = schema.properties[key].type;
    const v = message[key];
    if (t === "array") assert.ok(Array.isArray(v), `${topic}.${key} is not an array`);
    else if (t === "number" || t === "integer") assert.equal(typeof v, "number", `${topic}.${key}`);
    else if (t === "string") assert.equal(typeof v, "string", `${topic}.${key}`);
    else if (t === "object") assert.equal(typeof v, "object", `${topic}.${key}`);
  }
}

function runCell(outDir, extra, onLine) {
  return new Promise((resolve, reject) => {
    const args = ["run", "--parts", String(PARTS), "--seed", String(SEED), "--out", outDir,
      "--no-report", "--record-rate", String(RATE_HZ), ...extra];
    const child = spawn(trackpick, args, { stdio: ["ignore", "pipe", "pipe"] });
    let text = "";
    const feed = (chunk) => {
      text += chunk.toString();
      let nl;
      while ((nl = text.indexOf("\n")) >= 0) {
        const line = text.slice(0, nl);
        text = text.slice(nl + 1);
        if (onLine) onLine(line);
      }
    };
    child.stdout.on("data", feed);
    child.stderr.on("data", feed);
    child.on("error", reject);
    child.on("exit", (code) => resolve(code));
  });
}

// records, dropped and sequence gaps from a control.tplog trailer
function tplogTrailer(file) {
  const b = readFileSync(file);
  const t = b.subarray(b.length - 32);
  assert.equal(t.subarray(0, 8).toString("latin1"), "TPLOGEND", "control log has no trailer");
  return {
    records: Number(t.readBigUInt64LE(8)),
    dropped: Number(t.readBigUInt64LE(16)),
    gaps: Number(t.readBigUInt64LE(24)),
  };
}

const live = { channels: new Map(), counts: new Map(), serverInfo: null, stallerGot: 0 };

test("a Foxglove WebSocket client watches a run live (a stalled client does not hold it up)",
  { timeout: 400000 }, async () => {
    let connected = null;
    const clientsDone = [];
    const code = await runCell(liveDir, ["--live", "0"], (line) => {
      const f = line.match(
        /recording: kinect (\d+) frames grabbed, (\d+) recorded; webcam (\d+) grabbed, (\d+) recorded/);
      if (f) Object.assign(frames, { kinectGrabbed: +f[1], kinect: +f[2], webcamGrabbed: +f[3],
        webcam: +f[4] });
      const m = line.match(/live view: ws:\/\/127\.0\.0\.1:(\d+)/);
      if (!m || connected) return;
      const url = `ws://127.0.0.1:${m[1]}`;
      connected = url;
      // the watching client
      const client = new FoxgloveClient({
        ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
      });
      const subs = new Map();
      client.on("serverInfo", (info) => { live.serverInfo = info; });
      client.on("advertise", (channels) => {
        for (const ch of channels) {
          live.channels.set(ch.id, ch);
          subs.set(client.subscribe(ch.id), ch);
        }
      });
      client.on("message", ({ subscriptionId, timestamp, data }) => {
        const ch = subs.get(subscriptionId);
        assert.ok(ch, `message on unknown subscription ${subscriptionId}`);
        assert.equal(typeof timestamp, "bigint");
        const text = new TextDecoder().decode(
          new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
        checkAgainstSchema(ch.topic, ch.schema, JSON.parse(text));
        live.counts.set(ch.topic, (live.counts.get(ch.topic) ?? 0) + 1);
      });
      clientsDone.push(new Promise((resolve) => client.on("close", resolve)));
      // the stalled client: subscribes to everything, then stops reading its socket
      const staller = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
      let sub = 1;
      staller.on("message", (raw, isBinary) => {
        if (isBinary) { live.stallerGot++; return; }
        const msg = JSON.parse(raw.toString());
        if (msg.op === "advertise") {
          staller.send(JSON.stringify({ op: "subscribe",
            subscriptions: msg.channels.map((c) => ({ id: sub++, channelId: c.id })) }));
          setTimeout(() => staller.pause(), 200);
        }
      });
      staller.on("error", () => {});
      clientsDone.push(new Promise((resolve) => staller.on("close", resolve)));
    });
    assert.equal(code, 0, "the run failed");
    assert.ok(connected, "the run did not log its live view address");
    await Promise.race([Promise.all(clientsDone), new Promise((r) => setTimeout(r, 5000))]);
    assert.ok(live.serverInfo, "no serverInfo");
    const topics = [...live.channels.values()].map((c) => c.topic).sort();
    assert.deepEqual(topics, [...EXPECTED_TOPICS].sort());
    for (const ch of live.channels.values()) {
      assert.equal(ch.encoding, "json");
      assert.equal(ch.schemaEncoding, "jsonschema");
      if (CELL_SCHEMAS[ch.topic]) assert.equal(ch.schemaName, CELL_SCHEMAS[ch.topic], ch.topic);
      if (!MAY_BE_EMPTY.has(ch.topic))
        assert.ok((live.counts.get(ch.topic) ?? 0) > 0, `no message on ${ch.topic}`);
    }
    // the control loop never waited: its ring never overflowed
    const t = tplogTrailer(path.join(liveDir, "control.tplog"));
    assert.equal(t.dropped, 0);
    assert.equal(t.gaps, 0);
  });

test("@mcap/core reads the run's recording: schemas, counts against the run, time order",
  { timeout: 60000 }, async () => {
    const file = path.join(liveDir, "run.mcap");
    assert.ok(existsSync(file), "no run.mcap");
    const bytes = new Uint8Array(readFileSync(file));
    const decompressHandlers = {
      zstd: (buf, size) => decompress(buf, new Uint8Array(Number(size))),
    };
    // front to back, CRCs checked
    const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    stream.append(bytes);
    const schemas = new Map(), channels = new Map(), counts = new Map(), last = new Map();
    let header = null, footer = null, n = 0;
    const outcomes = [], tfTrees = [], partStates = [], images = new Map();
    for (let r; (r = stream.nextRecord()); ) {
      if (r.type === "Header") header = r;
      else if (r.type === "Footer") footer = r;
      else if (r.type === "Schema") schemas.set(r.id, r);
      else if (r.type === "Channel") channels.set(r.id, r);
      else if (r.type === "Message") {
        const ch = channels.get(r.channelId);
        assert.ok(ch, `message on undefined channel ${r.channelId}`);
        const prev = last.get(ch.topic);
        assert.ok(prev === undefined || r.logTime >= prev, `${ch.topic}: time goes back`);
        last.set(ch.topic, r.logTime);
        const schema = schemas.get(ch.schemaId);
        const msg = JSON.parse(new TextDecoder().decode(r.data));
        checkAgainstSchema(ch.topic, new TextDecoder().decode(schema.data), msg);
        counts.set(ch.topic, (counts.get(ch.topic) ?? 0) + 1);
        if (ch.topic === "/parts/outcome") outcomes.push(msg);
        if (ch.topic === "/tf") tfTrees.push(msg.transforms);
        if (ch.topic === "/parts/state") partStates.push(msg);
        if (["/kinect/rgb", "/kinect/depth", "/webcam/image"].includes(ch.topic)) {
          if (!images.has(ch.topic)) images.set(ch.topic, []);
          images.get(ch.topic).push(msg);
        }
        n++;
      }
    }
    assert.ok(stream.done(), "the stream reader did not reach the end");
    assert.equal(header.library, "trackpick");
    assert.ok(footer && footer.summaryStart > 0n, "no summary");
    assert.deepEqual([...new Set([...channels.values()].map((c) => c.topic))].sort(),
      [...EXPECTED_TOPICS].sort());
    for (const ch of channels.values()) {
      const s = schemas.get(ch.schemaId);
      assert.ok(s, `${ch.topic} has no schema`);
      assert.equal(s.encoding, "jsonschema");
      assert.equal(ch.messageEncoding, "json");
      if (CELL_SCHEMAS[ch.topic]) assert.equal(s.name, CELL_SCHEMAS[ch.topic], ch.topic);
      if (!MAY_BE_EMPTY.has(ch.topic))
        assert.ok((counts.get(ch.topic) ?? 0) > 0, `no message on ${ch.topic}`);
    }
    // the images: as many as the run says it recorded of the frames the cell grabbed (5 Hz at
    // most per camera, and every frame recognized); JPEG RGB, 16UC1 depth of the whole frame
    assert.ok(frames.kinect > 0 && frames.kinect <= frames.kinectGrabbed, JSON.stringify(frames));
    assert.ok(frames.webcam > 0 && frames.webcam <= frames.webcamGrabbed, JSON.stringify(frames));
    for (const topic of ["/kinect/rgb", "/kinect/depth", "/kinect/calibration"])
      assert.equal(counts.get(topic), frames.kinect, topic);
    for (const topic of ["/webcam/image", "/webcam/calibration"])
      assert.equal(counts.get(topic), frames.webcam, topic);
    for (const topic of ["/kinect/rgb", "/webcam/image"])
      for (const m of images.get(topic)) {
        assert.equal(m.format, "jpeg");
        const jpeg = Buffer.from(m.data, "base64");
        assert.ok(jpeg[0] === 0xff && jpeg[1] === 0xd8, `${topic}: not a JPEG`);
      }
    for (const m of images.get("/kinect/depth")) {
      assert.equal(m.encoding, "16UC1");
      assert.equal(m.step, 2 * m.width);
      assert.equal(Buffer.from(m.data, "base64").length, m.step * m.height);
      assert.equal(m.frame_id, "kinect");
    }
    // every part's state changes are its timeline in the summary (records of light-sensor
    // edges that were no part are forgotten and not in the summary)
    const forgotten = new Set(partStates.filter((m) => m.forgotten).map((m) => m.part));
    const byPart = new Map();
    for (const m of partStates) {
      if (m.forgotten || forgotten.has(m.part)) continue;
      if (!byPart.has(m.part)) byPart.set(m.part, []);
      byPart.get(m.part).push({ state: m.state, t_s: m.t_s });
      assert.equal(m.in_flight, m.queue.length);
    }
    const summaryStates = JSON.parse(readFileSync(path.join(liveDir, "summary.json"), "utf8"))
      .parts.map((p) => p.states);
    assert.deepEqual([...byPart.keys()].sort((a, b) => a - b).map((k) => byPart.get(k)),
      summaryStates);
    assert.match(schemas.get([...channels.values()].find((c) => c.topic === "/tf").schemaId).name,
      /^foxglove\.FrameTransforms$/);
    // /tf is the arm's tree: one chain from base through the seven link frames to the tool
    for (const tree of tfTrees) {
      assert.equal(tree.length, 8, "base -> 7 links -> tool");
      assert.equal(tree[0].parent_frame_id, "base");
      for (let i = 1; i < tree.length; i++)
        assert.equal(tree[i].parent_frame_id, tree[i - 1].child_frame_id, "a broken chain");
      assert.equal(tree[tree.length - 1].child_frame_id, "tool");
    }

    // the indexed view agrees: statistics, chunk indexes, every message reachable by index
    const reader = await McapIndexedReader.Initialize({
      readable: {
        size: async () => BigInt(bytes.length),
        read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
      },
      decompressHandlers,
    });
    assert.equal(Number(reader.statistics.messageCount), n);
    assert.ok(reader.chunkIndexes.length > 0);
    let indexed = 0;
    for await (const _ of reader.readMessages({ validateCrcs: true })) indexed++;
    assert.equal(indexed, n);

    // joint states at the configured rate over the control log's cycles (1 kHz)
    const t = tplogTrailer(path.join(liveDir, "control.tplog"));
    const expected = (t.records * RATE_HZ) / 1000;
    const joints = counts.get("/joint_states");
    assert.ok(Math.abs(joints - expected) <= 2,
      `${joints} joint states for ${t.records} cycles at ${RATE_HZ} Hz (expected ${expected})`);
    assert.equal(counts.get("/joint_commands"), joints);
    // one outcome per part, as in the summary
    const summary = JSON.parse(readFileSync(path.join(liveDir, "summary.json"), "utf8"));
    assert.equal(summary.parts.length, PARTS);
    assert.deepEqual(outcomes.map((o) => [o.part, o.outcome]),
      summary.parts.map((p) => [p.index, p.outcome]));
  });

test("the same run without the live view is the same run (the live view does not disturb it)",
  { timeout: 400000 }, async () => {
    const code = await runCell(plainDir, []);
    assert.equal(code, 0);
    const a = JSON.parse(readFileSync(path.join(liveDir, "summary.json"), "utf8"));
    const b = JSON.parse(readFileSync(path.join(plainDir, "summary.json"), "utf8"));
    assert.equal(a.sim_time_s, b.sim_time_s);
    assert.deepEqual(a.parts.map((p) => [p.outcome, p.cycle_s, p.arrival_s]),
      b.parts.map((p) => [p.outcome, p.cycle_s, p.arrival_s]));
    assert.equal(tplogTrailer(path.join(liveDir, "control.tplog")).records,
      tplogTrailer(path.join(plainDir, "control.tplog")).records);
  });
