// Reads every MCAP file of a hopper bag with Foxglove's own JavaScript libraries: the
// indexed reader and the stream reader of @mcap/core, each schema parsed by
// @foxglove/rosmsg, every message decoded by @foxglove/rosmsg2-serialization.
// Prints one JSON object: {"indexed": {topic: n}, "stream": {topic: n}, "errors": [...],
// "sample": {topic: first decoded message}}. Usage: node check_bag.mjs FILE.mcap [...]
import { open, readFile } from "node:fs/promises";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import zstd from "@foxglove/wasm-zstd";

const decompressHandlers = { zstd: (data, size) => zstd.decompress(data, Number(size)) };

function readerFor(schema) {
  return new MessageReader(parse(new TextDecoder().decode(schema.data), { ros2: true }));
}

function fileReadable(handle) {
  return {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, size) => {
      const buf = new Uint8Array(Number(size));
      await handle.read(buf, 0, Number(size), Number(offset));
      return buf;
    },
  };
}

function count(counts, topic) {
  counts[topic] = (counts[topic] ?? 0) + 1;
}

const replacer = (_k, v) => (typeof v === "bigint" ? v.toString() : ArrayBuffer.isView(v) ? Array.from(v).slice(0, 16) : v);

async function indexed(path, out) {
  const handle = await open(path, "r");
  try {
    const reader = await McapIndexedReader.Initialize({ readable: fileReadable(handle), decompressHandlers });
    const readers = new Map();
    for (const [id, ch] of reader.channelsById) {
      readers.set(id, { topic: ch.topic, reader: readerFor(reader.schemasById.get(ch.schemaId)) });
    }
    for await (const msg of reader.readMessages({ validateCrcs: true })) {
      const { topic, reader: r } = readers.get(msg.channelId);
      const decoded = r.readMessage(msg.data);
      if (!(topic in out.sample)) out.sample[topic] = decoded;
      count(out.indexed, topic);
    }
  } finally {
    await handle.close();
  }
}

async function stream(path, out) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(await readFile(path));
  const schemas = new Map();
  const channels = new Map();
  for (let rec; (rec = reader.nextRecord()); ) {
    if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") channels.set(rec.id, { topic: rec.topic, reader: readerFor(schemas.get(rec.schemaId)) });
    else if (rec.type === "Message") {
      const { topic, reader: r } = channels.get(rec.channelId);
      r.readMessage(rec.data);
      count(out.stream, topic);
    }
  }
  if (!reader.done()) out.errors.push(`${path}: stream reader did not reach the end`);
}

const out = { indexed: {}, stream: {}, errors: [], sample: {} };
await zstd.isLoaded;
for (const path of process.argv.slice(2)) {
  try {
    await indexed(path, out);
    await stream(path, out);
  } catch (e) {
    out.errors.push(`${path}: ${e.message}`);
  }
}
console.log(JSON.stringify(out, replacer));
