// What every part of the dashboard shares: the server's REST API with the page's token, the
// transcript the answers go to, and the width of a plot.
export const token = new URLSearchParams(location.search).get("token") ?? "";
export const api = (path: string) => `/api/v1${path}`;
export const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;
// A text that comes with every stream frame: written only when it changed (the same string written again
// 50 times a second still costs a layout and a paint each time).
export function setText(id: string, text: string): void {
  const e = document.getElementById(id);
  if (e && e.textContent !== text) e.textContent = text;
}

// Every /api/v1 route but /health needs the token (the page got it in its URL). A request the server
// never answered (it is down, the network is gone) is a 503 with the reason, never an exception.
export const authorized = { Authorization: `Bearer ${token}` };
export const UNREACHABLE = "the server does not answer";
function unreachable(): Response {
  return new Response(JSON.stringify({ error: UNREACHABLE }), { status: 503, headers: { "Content-Type": "application/json" } });
}
export function get(path: string): Promise<Response> { return fetch(api(path), { headers: authorized }).catch(unreachable); }

export async function post(path: string, body: unknown, method = "POST"): Promise<{ status: number; json: any }> {
  const r = await fetch(api(path), { method, headers: { "Content-Type": "application/json", ...authorized }, body: body === undefined ? undefined : JSON.stringify(body) })
    .catch(unreachable);
  let json: any = null;
  try { json = await r.json(); } catch { json = { error: "no JSON in the answer" }; }
  return { status: r.status, json };
}

// A line of the transcript (cls: "robot", "refused", "error", "heard", "past").
export function note(text: string, cls = "", choices: { label: string; onclick: () => void }[] = []) {
  const li = document.createElement("li");
  li.textContent = text;
  if (cls) li.className = cls;
  for (const c of choices) {  // e.g. the sentences meant after a command that was not understood
    const b = document.createElement("button");
    b.textContent = c.label;
    b.className = "choice";
    b.setAttribute("aria-label", `say "${c.label}"`);
    b.addEventListener("click", c.onclick);
    li.append(" ", b);
  }
  const t = $("transcript");
  t.appendChild(li);
  t.scrollTop = t.scrollHeight;  // the list scrolls, never the page
}

// A plot as wide as its box allows, at most 460 px (a phone's column is narrower).
export const plotWidth = (box: HTMLElement) => Math.max(240, Math.min(460, box.clientWidth || 460));
