// The stream: one WebSocket to /api/v1/stream with the page's token (and spoken replies), reconnecting by
// itself (after 0.5 s, doubling to 5 s); every frame is parsed and checked (messages.ts) before the
// handler sees it. The same socket carries the microphone's audio out.
import { api, token } from "./common";
import { parseStreamMessage, type StreamMessage } from "./messages";

export interface StreamHandlers {
  opened(): void;
  closed(): void;
  message(m: StreamMessage): void;
}

export class Stream {
  private ws: WebSocket | null = null;
  private retry = 500;
  constructor(private readonly on: StreamHandlers) {}

  connect(): void {
    const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}${api("/stream")}?token=${token}&speech=1`);
    ws.binaryType = "arraybuffer";
    ws.onopen = () => {
      this.retry = 500;
      this.on.opened();
    };
    ws.onclose = () => {
      this.on.closed();
      setTimeout(() => this.connect(), this.retry);
      this.retry = Math.min(this.retry * 2, 5000);
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data !== "string") return;
      const m = parseStreamMessage(ev.data);
      if (m) this.on.message(m);
    };
    this.ws = ws;
  }

  get isOpen(): boolean { return this.ws?.readyState === WebSocket.OPEN; }

  /// Send a frame if the socket is open (false: it is not).
  send(data: string | ArrayBuffer | ArrayBufferView): boolean {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(data);
    return true;
  }
}
