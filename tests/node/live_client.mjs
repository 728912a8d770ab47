// Watches lan2cb's live view with Foxglove's own WebSocket client (@foxglove/ws-protocol over the
// `ws` package; Node 20 has no global WebSocket without a flag) and prints one JSON summary line.
//
// Usage: node tests/node/live_client.mjs ws://127.0.0.1:PORT [--seconds 20]
//
// It subscribes to every channel the server advertises, decodes each message (protobuf: types
// built with protobufjs from the advertised base64 FileDescriptorSet; json: JSON.parse) and stops
// once it has seen the world (/world), the bodies (/bodies) and the robots move (two /robots/poses
// and two /tf messages with different positions), or when --seconds have passed. The summary:
//   subprotocol, channels ([{topic, encoding, schemaName, schemaEncoding}]), messages ({topic: n}),
//   robot_entities / object_entities (most /bodies entities named robot<id> / object<id>),
//   robot_ids (the ids of those entities), regions (the texts of the /world region entities),
//   robot_frames (/tf child frames robot<id>), poses_moved, tf_moved, robot_poses (poses per
//   /robots/poses message), tree_nodes (nodes in the last /tree message), log_lines (a few),
//   decode_errors, errors, elapsed_s.
// The exit status is 0 when the summary was printed (the test judges it), 2 on bad arguments.

import wsProtocol from "@foxglove/ws-protocol"; // CommonJS: its exports via the default import
import protobuf from "protobufjs";
import "protobufjs/ext/descriptor.js";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const args = process.argv.slice(2);
const url = args.find((a) => a.startsWith("ws://") || a.startsWith("wss://"));
const secondsAt = args.indexOf("--seconds");
const seconds = secondsAt >= 0 ? Number(args[secondsAt + 1]) : 20;
if (!url || !Number.isFinite(seconds) || seconds <= 0) {
  process.stderr.write("usage: node live_client.mjs ws://HOST:PORT [--seconds N]\n");
  process.exit(2);
}

const started = Date.now();
const channels = new Map(); // channel id -> {channel, decode}
const bySubscription = new Map(); // subscription id -> channel id
const summary = {
  subprotocol: null,
  channels: [],
  messages: {},
  robot_entities: 0,
  object_entities: 0,
  robot_ids: [],
  regions: [],
  robot_frames: [],
  poses_moved: false,
  tf_moved: false,
  robot_poses: 0,
  tree_nodes: 0,
  log_lines: [],
  decode_errors: [],
  errors: [],
  elapsed_s: 0,
};
let firstPoses = null;
let firstTf = null;

function decoderFor(channel) {
  if (channel.encoding === "json") {
    const text = new TextDecoder();
    return (data) => JSON.parse(text.decode(data));
  }
  if (channel.encoding === "protobuf" && channel.schemaEncoding === "protobuf") {
    const bytes = Buffer.from(channel.schema, "base64");
    const root = protobuf.Root.fromDescriptor(bytes);
    const type = root.lookupType(channel.schemaName);
    return (data) =>
      type.toObject(type.decode(data), { longs: Number, enums: String, defaults: true });
  }
  throw new Error(`${channel.topic}: no decoder for ${channel.encoding}/${channel.schemaEncoding}`);
}

const near = (a, b) => Math.abs(a - b) < 1e-9;
const positions = (list, get) => list.map((item) => [get(item).x, get(item).y]);
const moved = (a, b) =>
  a.length === b.length && a.some(([x, y], k) => !near(x, b[k][0]) || !near(y, b[k][1]));

function take(topic, message) {
  summary.messages[topic] = (summary.messages[topic] ?? 0) + 1;
  if (topic === "/bodies") {
    const ids = message.entities.map((e) => e.id);
    const robots = ids.filter((id) => /^robot\d+$/.test(id));
    summary.robot_entities = Math.max(summary.robot_entities, robots.length);
    summary.object_entities = Math.max(
      summary.object_entities,
      ids.filter((id) => /^object\d+$/.test(id)).length,
    );
    if (robots.length >= summary.robot_ids.length) {
      summary.robot_ids = robots.map((id) => Number(id.slice(5))).sort((a, b) => a - b);
    }
  } else if (topic === "/world") {
    const regions = message.entities.filter((e) => /^region\d+$/.test(e.id));
    summary.regions = regions.flatMap((e) => e.texts.map((t) => t.text)).sort();
  } else if (topic === "/robots/poses") {
    summary.robot_poses = message.poses.length;
    const now = positions(message.poses, (p) => p.position);
    if (firstPoses === null) firstPoses = now;
    else if (moved(firstPoses, now)) summary.poses_moved = true;
  } else if (topic === "/tf") {
    const robots = message.transforms.filter((t) => /^robot\d+$/.test(t.childFrameId));
    summary.robot_frames = robots.map((t) => t.childFrameId).sort();
    const now = positions(robots, (t) => t.translation);
    if (firstTf === null) firstTf = now;
    else if (moved(firstTf, now)) summary.tf_moved = true;
  } else if (topic === "/tree") {
    summary.tree_nodes = message.nodes.length;
  } else if (topic === "/log") {
    if (summary.log_lines.length < 5) summary.log_lines.push(message.message);
  }
}

const done = () =>
  summary.regions.length > 0 && summary.robot_entities > 0 && summary.poses_moved && summary.tf_moved;

let finished = false;
function finish(client) {
  if (finished) return;
  finished = true;
  summary.elapsed_s = (Date.now() - started) / 1000;
  process.stdout.write(`${JSON.stringify(summary)}\n`);
  try {
    client.close();
  } catch (error) {
    summary.errors.push(String(error));
  }
  setTimeout(() => process.exit(0), 200).unref();
}

// foxglove-sdk's server accepts only "foxglove.sdk.v1" (the same protocol as the older name
// FoxgloveClient.SUPPORTED_SUBPROTOCOL, "foxglove.websocket.v1", which it answers with HTTP 400):
// both are offered, as current Foxglove clients do.
const ws = new WebSocket(url, ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const timer = setTimeout(() => finish(client), seconds * 1000);

client.on("open", () => {
  summary.subprotocol = ws.protocol;
});
client.on("error", (error) => summary.errors.push(String(error?.message ?? error)));
client.on("close", () => {
  clearTimeout(timer);
  finish(client);
});
client.on("advertise", (list) => {
  for (const channel of list) {
    summary.channels.push({
      topic: channel.topic,
      encoding: channel.encoding,
      schemaName: channel.schemaName,
      schemaEncoding: channel.schemaEncoding ?? null,
    });
    let decode;
    try {
      decode = decoderFor(channel);
    } catch (error) {
      summary.decode_errors.push(`${channel.topic}: ${error.message}`);
      continue;
    }
    channels.set(channel.id, { channel, decode });
    bySubscription.set(client.subscribe(channel.id), channel.id);
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const entry = channels.get(bySubscription.get(subscriptionId));
  if (!entry) return;
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  let message;
  try {
    message = entry.decode(bytes);
  } catch (error) {
    if (summary.decode_errors.length < 10) {
      summary.decode_errors.push(`${entry.channel.topic}: ${error.message}`);
    }
    return;
  }
  take(entry.channel.topic, message);
  if (done()) {
    clearTimeout(timer);
    finish(client);
  }
});
