// AudioWorklet: the microphone at the context's rate in, 16 kHz mono s16le chunks of 20 ms out (to the
// main thread, which sends them as binary WebSocket frames), with the chunk's RMS level for the meter.
// Resampling: a moving-average low-pass over the source samples of each output sample (anti-aliasing),
// then linear interpolation at the output instants.
class MicProcessor extends AudioWorkletProcessor {
  constructor() {
    super();
    this.step = sampleRate / 16000;  // source samples per output sample
    this.pos = 0;                     // fractional position of the next output sample in the source
    this.prev = 0;
    this.out = new Int16Array(320);
    this.n = 0;
    this.energy = 0;
  }
  process(inputs) {
    const ch = inputs[0] && inputs[0][0];
    if (!ch) return true;
    const w = Math.max(1, Math.round(this.step));
    // Low-pass: average over the last w samples.
    const lp = new Float32Array(ch.length);
    let acc = 0;
    for (let i = 0; i < ch.length; ++i) {
      acc += ch[i] - (i >= w ? ch[i - w] : 0);
      lp[i] = acc / Math.min(w, i + 1);
    }
    while (this.pos < ch.length) {
      const i = Math.floor(this.pos), f = this.pos - i;
      const a = i > 0 ? lp[i - 1] : this.prev, b = lp[i];
      const v = Math.max(-1, Math.min(1, a + (b - a) * f));
      this.out[this.n++] = v * 32767;
      this.energy += v * v;
      if (this.n === this.out.length) {
        this.port.postMessage({ pcm: this.out.buffer.slice(0), rms: Math.sqrt(this.energy / this.n) });
        this.n = 0;
        this.energy = 0;
      }
      this.pos += this.step;
    }
    this.pos -= ch.length;
    this.prev = lp[ch.length - 1];
    return true;
  }
}
registerProcessor("mic-processor", MicProcessor);
