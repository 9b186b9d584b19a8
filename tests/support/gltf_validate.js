// SPDX-License-Identifier: Apache-2.0
// Runs the Khronos glTF-Validator (npm package gltf-validator, installed by `firmware/scripts/dev
// deps` into <build>/npm) over .glb/.gltf files and prints each file's issue counts and messages.
//
//   node gltf_validate.js NPM_PREFIX [--json] FILE...
//
// Exit status: 0 when no file has an error, 1 when one has, 77 (the tests' "skipped") when the
// package is not installed under NPM_PREFIX, 2 for bad arguments.
'use strict';
const fs = require('fs');
const path = require('path');

const args = process.argv.slice(2);
if (args.length < 2) {
  console.error('usage: node gltf_validate.js NPM_PREFIX [--json] FILE...');
  process.exit(2);
}
const prefix = args.shift();
const json = args[0] === '--json';
if (json) args.shift();

let validator;
try {
  validator = require(path.join(path.resolve(prefix), 'node_modules', 'gltf-validator'));
} catch (e) {
  console.error(`gltf-validator is not installed under ${prefix} (run firmware/scripts/dev deps)`);
  process.exit(77);
}

async function main() {
  let failed = false;
  for (const file of args) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 0,
      writeTimestamp: false,
    });
    const n = report.issues;
    console.log(`${file}: ${n.numErrors} errors, ${n.numWarnings} warnings, ${n.numInfos} infos, ` +
                `${n.numHints} hints (glTF-Validator ${report.validatorVersion})`);
    for (const m of n.messages) {
      const severity = ['error', 'warning', 'info', 'hint'][m.severity] || m.severity;
      console.log(`  ${severity} ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
    if (json) console.log(JSON.stringify(report, null, 2));
    if (n.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
}

main().catch((e) => {
  console.error(`gltf-validator failed: ${e}`);
  process.exit(1);
});
