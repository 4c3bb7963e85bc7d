// Build = copy the pinned uPlot distribution out of node_modules into web/vendor/, so the server can
// serve web/ as plain static files (no bundler: the sources are ES modules the browser loads directly).
import { copyFileSync, mkdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const vendor = join(here, 'vendor');
mkdirSync(vendor, { recursive: true });
for (const f of ['uPlot.esm.js', 'uPlot.min.css']) {
  copyFileSync(join(here, 'node_modules', 'uplot', 'dist', f), join(vendor, f));
}
console.log('web: vendor/uPlot.esm.js, vendor/uPlot.min.css');
