// Run the Khronos glTF-Validator on glTF / GLB files and print one JSON line per file.
//
//   node validate.mjs FILE [FILE...]
//
// Each line: {"file", "errors", "warnings", "infos", "hints", "codes": {CODE: severity},
// "counts": {CODE: n}, "messages": [first 20 {code, severity, pointer, message}]}.
// Severities are the validator's: 0 error, 1 warning, 2 info, 3 hint. External resources
// (buffers, images) are read relative to the asset. A file the validator cannot read at all gives
// {"file", "fatal": "..."}; the exit status is then 1. The gltf-validator package is resolved from
// this script's folder (tests/tools/node_modules), then from NODE_PATH.
import { createRequire } from 'node:module';
import fs from 'node:fs/promises';
import path from 'node:path';

function loadValidator() {
  const bases = [import.meta.url];
  for (const dir of (process.env.NODE_PATH || '').split(path.delimiter)) {
    if (dir) bases.push(path.join(path.resolve(dir), 'noop.js'));
  }
  let lastError = null;
  for (const base of bases) {
    try {
      return createRequire(base)('gltf-validator');
    } catch (e) {
      lastError = e;
    }
  }
  throw new Error(`cannot load gltf-validator (npm ci in tests/tools?): ${lastError}`);
}

async function validateFile(validator, file) {
  const full = path.resolve(file);
  const bytes = new Uint8Array(await fs.readFile(full));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(full),
    maxIssues: 0,
    writeTimestamp: false,
    externalResourceFunction: async (uri) =>
      new Uint8Array(await fs.readFile(path.resolve(path.dirname(full), decodeURIComponent(uri)))),
  });
  const issues = report.issues || {};
  const codes = {};
  const counts = {};
  for (const m of issues.messages || []) {
    codes[m.code] = m.code in codes ? Math.min(codes[m.code], m.severity) : m.severity;
    counts[m.code] = (counts[m.code] || 0) + 1;
  }
  return {
    file,
    errors: issues.numErrors ?? 0,
    warnings: issues.numWarnings ?? 0,
    infos: issues.numInfos ?? 0,
    hints: issues.numHints ?? 0,
    codes,
    counts,
    messages: (issues.messages || []).slice(0, 20).map((m) => ({
      code: m.code, severity: m.severity, pointer: m.pointer ?? null, message: m.message,
    })),
  };
}

async function main() {
  const files = process.argv.slice(2);
  if (files.length === 0) {
    process.stderr.write('usage: node validate.mjs FILE [FILE...]\n');
    process.exit(2);
  }
  const validator = loadValidator();
  let status = 0;
  for (const file of files) {
    let line;
    try {
      line = await validateFile(validator, file);
    } catch (e) {
      line = { file, fatal: String(e && e.message ? e.message : e) };
      status = 1;
    }
    process.stdout.write(JSON.stringify(line) + '\n');
  }
  process.exit(status);
}

main().catch((e) => {
  process.stderr.write(`validate.mjs: ${e && e.stack ? e.stack : e}\n`);
  process.exit(1);
});
