// The microphone, shared by dictation and enrolment: an AudioWorklet (public/mic-worklet.js) makes 16 kHz
// mono s16le chunks of 20 ms with their RMS level; every listener gets each chunk. Opened once, on first use.
export type MicListener = (pcm: ArrayBuffer, rms: number) => void;
const listeners = new Set<MicListener>();
let opened: Promise<void> | null = null;

export function openMic(): Promise<void> {
  opened ??= (async () => {
    const stream = await navigator.mediaDevices.getUserMedia({ audio: { channelCount: 1, echoCancellation: true, noiseSuppression: false } });
    const ctx = new AudioContext();
    await ctx.audioWorklet.addModule("./mic-worklet.js");
    const node = new AudioWorkletNode(ctx, "mic-processor");
    node.port.onmessage = (e) => {
      const { pcm, rms } = e.data as { pcm: ArrayBuffer; rms: number };
      for (const l of listeners) l(pcm, rms);
    };
    ctx.createMediaStreamSource(stream).connect(node);
  })().catch((e) => { opened = null; throw e; });
  return opened;
}
export function onMic(l: MicListener): () => void {
  listeners.add(l);
  return () => listeners.delete(l);
}
export const levelDb = (rms: number) => Math.max(-60, 20 * Math.log10(rms + 1e-9));

// 16 kHz mono s16le samples as a WAV file.
export function wavFile(chunks: ArrayBuffer[]): Blob {
  const n = chunks.reduce((s, c) => s + c.byteLength, 0);
  const h = new DataView(new ArrayBuffer(44));
  const text = (at: number, s: string) => { for (let i = 0; i < s.length; ++i) h.setUint8(at + i, s.charCodeAt(i)); };
  text(0, "RIFF"); h.setUint32(4, 36 + n, true); text(8, "WAVE"); text(12, "fmt ");
  h.setUint32(16, 16, true); h.setUint16(20, 1, true); h.setUint16(22, 1, true); h.setUint32(24, 16000, true);
  h.setUint32(28, 32000, true); h.setUint16(32, 2, true); h.setUint16(34, 16, true); text(36, "data"); h.setUint32(40, n, true);
  return new Blob([h.buffer, ...chunks], { type: "audio/wav" });
}
