// A busy machine on demand: `n` processes that keep a core each busy the way a compiler does (integer
// work over a working set far larger than the caches), at normal priority, until stop().
import { spawn } from 'node:child_process';

const BURN = `
const a = new Uint32Array(16 << 20);   // 64 MB: every pass misses the caches
let x = 1;
for (;;) { for (let i = 0; i < a.length; i += 16) { x = (x * 1103515245 + 12345) >>> 0; a[i] ^= x; } }`;

export function cpuLoad(n) {
  const procs = Array.from({ length: n }, () => spawn(process.execPath, ['-e', BURN], { stdio: 'ignore' }));
  return {
    pids: procs.map(p => p.pid),
    stop() { for (const p of procs) if (p.exitCode === null) p.kill('SIGKILL'); },
  };
}
