/// <reference types="vitest/config" />
import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vite';

const webRoot = fileURLToPath(new URL('.', import.meta.url));
// The cross-language contract (DESIGN.md section 3): signal.json, schemas, test vectors.
const sharedRoot = fileURLToPath(new URL('../shared', import.meta.url));

export default defineConfig({
  resolve: {
    alias: { '@shared': sharedRoot },
  },
  // JSX through esbuild's automatic runtime: no React plugin needed for a build.
  esbuild: { jsx: 'automatic' },
  server: {
    // The FastAPI server (`accmocap serve`, port 8000 under `make run`) owns /api.
    proxy: { '/api': 'http://127.0.0.1:8000' },
    fs: { allow: [webRoot, sharedRoot] },
  },
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    rollupOptions: {
      onwarn(warning, warn) {
        // react-router marks its modules "use client" (for React Server Components): harmless here.
        if (warning.code === 'MODULE_LEVEL_DIRECTIVE') return;
        warn(warning);
      },
    },
  },
  test: {
    include: ['src/**/*.test.ts', 'src/**/*.test.tsx'],
    environment: 'node',
  },
});
