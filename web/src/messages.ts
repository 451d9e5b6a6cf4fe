// What the server sends, typed, and the guards that check it before anything uses it: every message of
// the stream (state, event, precision, trajectories, drawing, recognized, reply, speech) and the REST
// answers the page reads. A message that does not pass is dropped (parseStreamMessage: null).

import type { components } from "./api-types";

// The REST API's types, generated from its description (server/api/schemas.json, GET /api/v1/openapi.json).
type Schemas = components["schemas"];
export type Cell = Schemas["Cell"];
export type Point = Schemas["PointCm"];
export type State = Schemas["State"];
export type Reproduction = Schemas["Reproduction"];
export interface Instruction { sentence: string; task_spaces: string[]; }
export type SpacePrecision = Omit<Schemas["Precision"]["task_spaces"][string], "instructions"> & { instructions: Record<string, Instruction> };
export type InstructionGroup = NonNullable<Schemas["Precision"]["instruction_groups"]>[number];
export type Precision = Omit<Schemas["Precision"], "task_spaces" | "times"> & { times: number[]; task_spaces: Record<string, SpacePrecision> };
export type Trajectory = Omit<Schemas["Trajectory"], "task_space"> & { task_space?: string };
export interface DrawnStroke { index: number; points: Point[]; }
/// An event of the server (GET /events, the stream's "event"): its type and what that type carries.
export interface ServerEvent { type: string; seq?: number; text?: string; id?: string; spoken?: boolean; result?: { reply?: string; onset?: boolean }; [k: string]: unknown; }

export type StreamMessage =
  | { type: "state"; state: State }
  | { type: "event"; event: ServerEvent }
  | { type: "precision"; precision: Precision }
  | { type: "trajectories"; task_spaces: Record<string, Trajectory> }
  | { type: "drawing"; reset: boolean; strokes: DrawnStroke[] }
  | { type: "recognized"; rejected: boolean; text: string; heard: string; keyword: boolean; onset: boolean }
  | { type: "reply"; spoken: boolean; accepted: boolean; reply: string }
  | { type: "speech"; wav_base64: string }
  | { type: "audio_ready" };

const isObject = (x: unknown): x is Record<string, any> => typeof x === "object" && x !== null && !Array.isArray(x);
const isNumbers = (x: unknown): x is number[] => Array.isArray(x) && x.every((v) => typeof v === "number");
const isPoint = (x: unknown): x is Point => Array.isArray(x) && x.length === 2 && typeof x[0] === "number" && typeof x[1] === "number";

export function isState(x: unknown): x is State {
  return isObject(x) && typeof x.mode === "string" && isObject(x.scene) && typeof x.demonstrations === "number" && typeof x.skill_learned === "boolean";
}
export function isPrecision(x: unknown): x is Precision {
  return isObject(x) && typeof x.learned === "boolean" && isNumbers(x.times) && isObject(x.task_spaces)
    && Object.values(x.task_spaces).every((s) => isObject(s) && typeof s.importance === "string" && isNumbers(s.precision));
}
export function isTrajectory(x: unknown): x is Trajectory {
  return isObject(x) && typeof x.kind === "string" && typeof x.dim === "number" && isNumbers(x.times) && Array.isArray(x.mean)
    && Array.isArray(x.std) && Array.isArray(x.demonstrations)
    && (x.reproduction === null || (isObject(x.reproduction) && isNumbers(x.reproduction.times) && Array.isArray(x.reproduction.values)));
}
export function isEvent(x: unknown): x is ServerEvent { return isObject(x) && typeof x.type === "string"; }
export function isReproduction(x: unknown): x is Reproduction {
  return isObject(x) && Array.isArray(x.strokes_cm) && x.strokes_cm.every((s: unknown) => Array.isArray(s) && s.every(isPoint))
    && (x.drawn !== true || (typeof x.d_min_cm === "number" && typeof x.d_max_cm === "number" && typeof x.length_cm === "number"));
}

export type DemonstrationRow = Schemas["DemonstrationList"][number];
export function isDemonstrationList(x: unknown): x is DemonstrationRow[] {
  return Array.isArray(x) && x.every((d) => isObject(d) && typeof d.id === "string" && typeof d.duration === "number");
}
export type SkillRow = Schemas["SkillList"]["skills"][number];
export function isSkillList(x: unknown): x is Schemas["SkillList"] {
  return isObject(x) && Array.isArray(x.skills) && x.skills.every((k: unknown) => isObject(k) && typeof k.name === "string");
}

/// A stream frame's text as a checked message, or null (not JSON, an unknown type, or a field missing).
export function parseStreamMessage(text: string): StreamMessage | null {
  let m: any;
  try { m = JSON.parse(text); } catch { return null; }
  if (!isObject(m)) return null;
  switch (m.type) {
    case "state": return isState(m.state) ? { type: "state", state: m.state } : null;
    case "event": return isEvent(m.event) ? { type: "event", event: m.event } : null;
    case "precision": return isPrecision(m.precision) ? { type: "precision", precision: m.precision } : null;
    case "trajectories":
      return isObject(m.task_spaces) && Object.values(m.task_spaces).every(isTrajectory) ? { type: "trajectories", task_spaces: m.task_spaces } : null;
    case "drawing": {
      if (!Array.isArray(m.strokes)) return null;
      const strokes = m.strokes.filter((s: any) => isObject(s) && typeof s.index === "number" && s.index >= 0 && Array.isArray(s.points) && s.points.every(isPoint));
      return { type: "drawing", reset: m.reset === true, strokes };
    }
    case "recognized":
      return { type: "recognized", rejected: m.rejected === true, text: typeof m.text === "string" ? m.text : "", heard: typeof m.heard === "string" ? m.heard : "",
               keyword: m.keyword === true, onset: m.onset === true };
    case "reply":
      return isObject(m.result) && typeof m.result.reply === "string"
        ? { type: "reply", spoken: m.result.spoken === true, accepted: m.result.accepted === true, reply: m.result.reply } : null;
    case "speech": return typeof m.wav_base64 === "string" ? { type: "speech", wav_base64: m.wav_base64 } : null;
    case "audio_ready": return { type: "audio_ready" };  // this stream's recogniser has its model
    default: return null;
  }
}
