// The page's file worker: holds one point-cloud file and maps it with ri-io's survey
// path (the same code as `ri map`), off the main thread so the page stays responsive
// however large the file. Messages in: open, extent, map, csv, png; every reply
// carries the request's id, and an error reply carries the reader's message.
import init, { CloudFile } from "./pkg/ri_wasm.js";

const ready = init();
let file = null; // CloudFile
let map = null; // CloudMap of the last successful map

function reply(msg, transfer = []) {
  self.postMessage(msg, transfer);
}

/** Progress after each chunk, at most ~20 messages a second. */
function progressFor(id, stage) {
  let last = 0;
  return (done, total) => {
    const now = performance.now();
    if (now - last < 50 && done < total) return;
    last = now;
    reply({ type: "progress", id, stage, done, total });
  };
}

function dropMap() {
  map?.free();
  map = null;
}

const handlers = {
  open({ id, bytes, name }) {
    dropMap();
    file?.free();
    file = null;
    const t0 = performance.now();
    file = new CloudFile(new Uint8Array(bytes), name);
    reply({ type: "opened", id, format: file.format, byteLength: file.byteLength, ms: performance.now() - t0 });
  },
  extent({ id, options }) {
    if (!file) throw new Error("no file is open");
    const t0 = performance.now();
    const e = file.extent(options, progressFor(id, "scanning"));
    reply({ type: "extent", id, extent: e, ms: performance.now() - t0 });
  },
  map({ id, options }) {
    if (!file) throw new Error("no file is open");
    // A failed map leaves no map behind: a download can never be of older settings.
    dropMap();
    const t0 = performance.now();
    const m = file.map(options, progressFor(id, "mapping"));
    const ms = performance.now() - t0;
    map = m;
    const arrays = {
      ri: m.ri(),
      riF64: m.riF64(),
      count: m.count(),
      state: m.state(),
      mean: m.meanM(),
      std: m.stdM(),
    };
    reply(
      {
        type: "mapped",
        id,
        ms,
        format: m.format,
        cols: m.cols,
        rows: m.rows,
        cellSize: m.cellSize,
        clearance: m.clearance,
        minPoints: m.minPoints,
        detrended: m.detrended,
        cornerM: m.cornerM,
        counts: m.counts(),
        stats: m.stats(),
        ...arrays,
      },
      Object.values(arrays).map((a) => a.buffer),
    );
  },
  csv({ id }) {
    if (!map) throw new Error("there is no map to save");
    const bytes = map.csv();
    reply({ type: "csv", id, bytes }, [bytes.buffer]);
  },
  png({ id, riMax, title }) {
    if (!map) throw new Error("there is no map to save");
    const bytes = map.png(riMax ?? undefined, title ?? undefined);
    reply({ type: "png", id, bytes }, [bytes.buffer]);
  },
};

self.onmessage = async (e) => {
  const msg = e.data;
  try {
    await ready;
    const h = handlers[msg.type];
    if (!h) throw new Error(`unknown request ${msg.type}`);
    h(msg);
  } catch (err) {
    if (msg.type === "map" || msg.type === "open") dropMap();
    // A trap inside the wasm (a Rust panic aborts) leaves the module unusable: say so,
    // and the page starts a fresh worker.
    const fatal = err instanceof WebAssembly.RuntimeError;
    reply({ type: "error", id: msg.id, request: msg.type, fatal, message: err instanceof Error ? err.message : String(err) });
  }
};
