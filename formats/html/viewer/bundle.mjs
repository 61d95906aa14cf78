// Bundles viewer.js with three.js into one minified script for the page (CMake runs it).
//   node bundle.mjs viewer.js out.js
import { buildSync } from 'esbuild';

const [entry, outfile] = process.argv.slice(2);
buildSync({ entryPoints: [entry], outfile, bundle: true, minify: true, format: 'iife', legalComments: 'eof', logLevel: 'warning' });
