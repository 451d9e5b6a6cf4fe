import { defineConfig } from "vite";

// The dashboard is served by lfd-server from web/dist (relative asset paths). The 3D view (three.js,
// ~665 kB minified) is a chunk of its own, loaded after the rest: the warning's limit is raised above it.
export default defineConfig({ base: "./", build: { outDir: "dist", emptyOutDir: true, chunkSizeWarningLimit: 800 } });
