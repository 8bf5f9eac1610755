// Vite build of the front-end into web/dist, which `subflow serve` serves at / (--web-root).
// Relative asset URLs (base './') let the same build be hosted under any path or origin; the
// shipped examples (../examples/*.json) are bundled at build time, so nothing is fetched from
// anywhere but the API at run time.
import { defineConfig } from 'vite';

export default defineConfig({
  base: './',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    target: 'es2022',
    chunkSizeWarningLimit: 1200,  // three.js alone is ~600 kB unminified
  },
  server: {
    fs: { allow: ['..'] },  // `npm run dev` reads ../examples and ../proto-schemas
    // `npm run dev` talks to a local `subflow serve` through the dev server (same origin).
    proxy: Object.fromEntries(['/v1', '/healthz', '/readyz', '/openapi.yaml'].map(
      (p) => [p, { target: process.env.SUBFLOW_API ?? 'http://127.0.0.1:8080', changeOrigin: true }])),
  },
});
