// Voice: push-to-talk and hands-free dictation, spoken replies. The microphone goes through an
// AudioWorklet (resampled to 16 kHz, s16le) to the stream as binary frames between {"type":
// "audio_start"} and {"type": "audio_end"}; the server's recogniser answers with {"type": "recognized"}
// (shown before it is applied) and {"type": "reply"}.
import { $ } from "./common";
import { levelDb, onMic, openMic } from "./mic";

type Send = (frame: string | ArrayBuffer | ArrayBufferView) => boolean;
let send: Send = () => false;
/// send: a frame to the stream (false when it is not open).
export function initVoice(s: Send) { send = s; }

let sending = false;
const voiceStatus = (t: string) => { $("voice-status").textContent = t; };
onMic((pcm, rms) => {
  $<HTMLMeterElement>("level").value = levelDb(rms);
  if (sending) send(pcm);
});
async function startTalking() {
  try {
    await openMic();
    if (!send(JSON.stringify({ type: "audio_start" }))) { voiceStatus("offline"); return; }
    sending = true;
    voiceStatus("starting the recogniser…");  // what is said meanwhile is heard once it has its model
  } catch (e) {
    voiceStatus(`no microphone: ${e}`);
  }
}
function stopTalking() {
  if (!sending) return;
  sending = false;
  send(JSON.stringify({ type: "audio_end" }));
  voiceStatus("");
}
const talk = $<HTMLButtonElement>("talk");
talk.addEventListener("mousedown", () => void startTalking());
talk.addEventListener("mouseup", stopTalking);
talk.addEventListener("mouseleave", () => { if (!$<HTMLInputElement>("hands-free").checked) stopTalking(); });
$<HTMLInputElement>("hands-free").addEventListener("change", (e) => {
  if ((e.target as HTMLInputElement).checked) void startTalking();
  else stopTalking();
});
export function playReply(wavBase64: string) {
  if ($<HTMLInputElement>("mute").checked) return;
  const a = new Audio(`data:audio/wav;base64,${wavBase64}`);
  a.play().catch(() => { /* autoplay may be refused until the page was clicked */ });
}

/// The server's recogniser for this dictation has loaded its model ({"type": "audio_ready"}).
export function recogniserReady() { if (sending) voiceStatus("listening"); }
/// The stream closed: a dictation under way ends (hands-free off).
export function connectionLost() {
  if (!sending) return;
  sending = false;
  $<HTMLInputElement>("hands-free").checked = false;
  voiceStatus("connection lost");
}
/// A dictation under way starts again (an object was named: the next recogniser has the name).
export function restartListening() {
  if (!sending) return;
  stopTalking();
  void startTalking();
}
