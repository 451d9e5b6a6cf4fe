import { defineConfig } from "vite";

// The dashboard is served by lfd-server from web/dist (relative asset paths).
export default defineConfig({ base: "./", build: { outDir: "dist", emptyOutDir: true } });
