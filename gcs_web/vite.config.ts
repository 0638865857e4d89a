/// <reference types="vitest/config" />
import { defineConfig } from "vite";

// `npm run dev` proxies the API to a running GCS (SKYDROP_GCS_URL, default the GCS's default port).
const gcs = process.env.SKYDROP_GCS_URL ?? "http://127.0.0.1:8000";

export default defineConfig({
  base: "/",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    sourcemap: true,
    chunkSizeWarningLimit: 800,
  },
  server: {
    proxy: {
      "/api": { target: gcs, ws: true, changeOrigin: true },
      "/openapi.json": { target: gcs },
    },
  },
  test: {
    include: ["tests/**/*.test.ts"],
    environment: "node",
  },
});
