// The Khronos glTF validator on one file: prints its report's issue counts and messages as JSON.
// node web/scripts/validate-gltf.mjs FILE.glb
import { readFile } from 'node:fs/promises';
import validator from 'gltf-validator';

const path = process.argv[2];
const data = new Uint8Array(await readFile(path));
const report = await validator.validateBytes(data, { maxIssues: 100 });
const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
process.stdout.write(JSON.stringify({ numErrors, numWarnings, numInfos, numHints, messages }));
