// Bundles the report's front end (src/main.js with three, uPlot and cytoscape from
// node_modules) into one IIFE script for inlining in the HTML. Run by apps/report/report.cmake:
//   node build.mjs <node_modules parent folder> <output bundle.js>
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const [, , modulesRoot, output] = process.argv;
if (!modulesRoot || !output) {
  console.error('usage: node build.mjs <folder holding node_modules> <output.js>');
  process.exit(2);
}
// esbuild lives in the build tree's node_modules (npm ci there), not next to this script.
const { build } = createRequire(path.join(path.resolve(modulesRoot), 'package.json'))('esbuild');
await build({
  entryPoints: [path.join(here, 'src', 'main.js')],
  bundle: true,
  format: 'iife',
  minify: true,
  target: ['es2020'],
  charset: 'ascii',
  legalComments: 'eof',
  nodePaths: [path.join(modulesRoot, 'node_modules')],
  outfile: output,
  logLevel: 'warning',
});
const text = readFileSync(output, 'latin1');
if (/<\/script/i.test(text) || /<!--/.test(text)) {
  console.error(`${output}: the bundle contains "</script" or "<!--" and cannot be inlined`);
  process.exit(1);
}
