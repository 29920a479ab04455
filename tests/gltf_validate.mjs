// Validates .glb files with the Khronos glTF validator (npm: gltf-validator). Exits 1 on any error
// or warning, printing the issues.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
const require = createRequire(process.env.GLTF_VALIDATOR_PREFIX + "/node_modules/");
const validator = require("gltf-validator");
let failed = false;
for (const path of process.argv.slice(2)) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(path)), {
    maxIssues: 50,
    ignoredIssues: ["UNUSED_OBJECT"],
  });
  const { numErrors, numWarnings, messages } = report.issues;
  console.log(`${path}: ${numErrors} errors, ${numWarnings} warnings`);
  for (const m of messages) if (m.severity <= 1) console.log(`  ${m.code} ${m.pointer ?? ""}: ${m.message}`);
  if (numErrors > 0 || numWarnings > 0) failed = true;
}
process.exit(failed ? 1 : 0);
