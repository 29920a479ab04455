// Loading Google's draco3d WebAssembly decoder with a ceiling on its heap. The decoder grows its
// memory on demand up to 2 GB; a hostile stream that got past the head checks could make it try.
// Emscripten lets the page instantiate the module itself, so the heap-resize import is wrapped
// to refuse growth past `maxHeapBytes`: the allocation fails inside Draco, which aborts, and the
// reader reports the cluster instead of the tab taking the memory. (Emscripten may round an allowed
// growth up by 20 %, so the heap stays under 1.2 x the limit.)

/**
 * Resolves to a draco3d decoder module. `factory` is draco3d's DracoDecoderModule (in Node:
 * require("draco3d").createDecoderModule; in a page: the global that draco_decoder_nodejs.js
 * defines), `wasmBinary` the bytes of draco_decoder.wasm.
 */
export async function loadDracoDecoder(factory, wasmBinary, { maxHeapBytes = 512 << 20 } = {}) {
  // Draco aborts when an allocation fails (it is built without exception handling), and an
  // aborted module is dead: `aborted` tells the caller to load a fresh one for the next file.
  let module = null;
  module = await factory({
    maxHeapBytes,
    print: () => {},
    printErr: () => {},
    onAbort: () => {
      if (module) module.aborted = true;
    },
    instantiateWasm(imports, done) {
      for (const group of Object.values(imports))
        for (const [name, fn] of Object.entries(group))
          if (typeof fn === "function" && fn.toString().includes(".grow("))
            group[name] = (bytes) => ((bytes >>> 0) > maxHeapBytes ? false : fn(bytes));
      WebAssembly.instantiate(wasmBinary, imports).then((r) => done(r.instance, r.module));
      return {};
    },
  });
  module.aborted = false;
  return module;
}

/** The decoder in Node.js, from the draco3d package this one depends on. */
export async function loadDracoDecoderNode(options) {
  const { createRequire } = await import("node:module");
  const { readFile } = await import("node:fs/promises");
  const require = createRequire(import.meta.url);
  const factory = require("draco3d").createDecoderModule;
  const wasm = await readFile(require.resolve("draco3d/draco_decoder.wasm"));
  return loadDracoDecoder(factory, wasm, options);
}
