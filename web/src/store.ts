// What the page knows, in one place: the robot's latest state from the stream, the drawing so far (the
// stream's strokes), whether the stream is open. The stream's handlers write it; the panels read it.
import type { Point, State } from "./messages";

export const store: { state: State | null; strokes: Point[][]; online: boolean } = { state: null, strokes: [], online: false };
