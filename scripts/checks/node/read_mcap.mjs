// Reads hsim logs with the Node MCAP readers Foxglove itself uses (@mcap/core, @mcap/nodejs,
// zstd through @foxglove/wasm-zstd) and decodes every message with
// protobufjs from the schema in the file, as Foxglove does: for every file, the summary and its
// statistics, every message of every channel, counts per channel against the statistics, and
// log times that never decrease within a channel. Exits non-zero on the first failure.
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import zstd from "@foxglove/wasm-zstd";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";

await zstd.isLoaded;
const decompressHandlers = {
  zstd: (buffer, decompressedSize) => zstd.decompress(buffer, Number(decompressedSize)),
};

function fail(msg) {
  console.error(msg);
  process.exit(1);
}

for (const path of process.argv.slice(2)) {
  const handle = await open(path, "r");
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle),
      decompressHandlers,
    });
    const types = new Map();
    for (const [id, ch] of reader.channelsById) {
      const schema = reader.schemasById.get(ch.schemaId);
      if (schema.encoding !== "protobuf" || ch.messageEncoding !== "protobuf") {
        fail(`${path}: ${ch.topic} is not protobuf`);
      }
      const root = protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(schema.data));
      types.set(id, root.lookupType(schema.name));
    }
    const stats = reader.statistics;
    if (!stats) fail(`${path}: no statistics`);
    const counts = new Map();
    const last = new Map();
    let total = 0n;
    for await (const msg of reader.readMessages()) {
      counts.set(msg.channelId, (counts.get(msg.channelId) ?? 0n) + 1n);
      const prev = last.get(msg.channelId);
      if (prev !== undefined && msg.logTime < prev) {
        fail(`${path}: log time decreased on channel ${msg.channelId}`);
      }
      last.set(msg.channelId, msg.logTime);
      const decoded = types.get(msg.channelId).decode(msg.data);
      const ts = decoded.timestamp;
      if (ts && BigInt(ts.seconds) * 1000000000n + BigInt(ts.nanos) !== msg.logTime) {
        fail(`${path}: channel ${msg.channelId}: timestamp differs from the log time ${msg.logTime}`);
      }
      total += 1n;
    }
    if (total !== stats.messageCount) fail(`${path}: read ${total} messages, statistics say ${stats.messageCount}`);
    for (const [id, n] of stats.channelMessageCounts) {
      if ((counts.get(id) ?? 0n) !== n) fail(`${path}: channel ${id}: read ${counts.get(id)}, statistics say ${n}`);
    }
    const topics = [...reader.channelsById.values()].map((c) => c.topic).sort();
    console.log(`${path}: ok with @mcap/core (${total} messages on ${topics.join(" ")})`);
  } finally {
    await handle.close();
  }
}
