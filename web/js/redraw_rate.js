// How often the live view redraws. It asks for an animation frame only when new samples have arrived
// (the stream sends 50 frames/s) and only once the last redraw is long enough ago (waiting on a timer
// meanwhile, not in idle frames): every frame while animation frames come on time and a redraw is
// cheap; at most one in 2, 4 or 8 frame times (30, 15, 7.5 redraws/s) while the frame budget is being
// missed. Judged once a second over that
// second: more than a quarter of the frames late (the callback ran more than 1.5 frame times after
// it was asked for: the machine or the page is busy) or redraws costing more than a quarter of a
// frame on average → one step slower; under a tenth late and redraws under a tenth of a frame for
// two seconds in a row → one step faster. The first second (compilation, the first full paint) only
// measures. A hidden tab gets no animation frames at all and so draws nothing.

export const FRAME_MS = 1000 / 60;   // the display's frame budget
const MAX_DIVIDER = 8;
const JUDGE_MS = 1000;
const LATE_SLOW = 0.25, LATE_FAST = 0.1;
const COST_SLOW_MS = FRAME_MS / 4, COST_FAST_MS = FRAME_MS / 10;
const HEALTHY_TO_SPEED_UP = 2;      // judged seconds

export class RedrawRate {
  constructor() {
    this.divider = 1;        // redraws at least divider frame times apart
    this.lastRedraw = -Infinity;
    this.windowStart = null;
    this.judged = 0;
    this.healthy = 0;
    this.frames = 0; this.late = 0; this.redraws = 0; this.cost_ms = 0;
    this.last = null;        // the last judged second: {late_share, cost_ms, divider}
  }
  /** How long (ms) from `now` until the next redraw is allowed; 0: at once. */
  wait(now) { return Math.max(0, this.lastRedraw + (this.divider - 0.5) * FRAME_MS - now); }
  /** An animation frame asked for at `asked` (ms, performance.now()) runs at `now`, and redraws. */
  frame(now, asked) {
    if (this.windowStart === null) this.windowStart = now;
    this.frames++;
    if (now - asked > 1.5 * FRAME_MS) this.late++;
    if (now - this.windowStart >= JUDGE_MS) this.judge(now);
    this.lastRedraw = now;
  }
  /** After a redraw: what it cost (ms of main-thread time). */
  drew(cost_ms) { this.redraws++; this.cost_ms += cost_ms; }
  judge(now) {
    const lateShare = this.frames ? this.late / this.frames : 0;
    const cost = this.redraws ? this.cost_ms / this.redraws : 0;
    if (this.judged++ > 0) {
      if (lateShare > LATE_SLOW || cost > COST_SLOW_MS) {
        this.healthy = 0;
        if (this.divider < MAX_DIVIDER) this.divider *= 2;
      } else if (lateShare < LATE_FAST && cost < COST_FAST_MS) {
        if (++this.healthy >= HEALTHY_TO_SPEED_UP && this.divider > 1) { this.divider /= 2; this.healthy = 0; }
      } else this.healthy = 0;
    }
    this.last = { late_share: lateShare, cost_ms: cost, divider: this.divider };
    this.windowStart = now; this.frames = 0; this.late = 0; this.redraws = 0; this.cost_ms = 0;
  }
  /** Animation frames were paused (hidden tab): that wait says nothing about the machine. */
  resume() { this.windowStart = null; this.frames = 0; this.late = 0; this.redraws = 0; this.cost_ms = 0; }
  /** The most redraws per second allowed now. */
  get maxRedrawsPerSecond() { return 1000 / (FRAME_MS * this.divider); }
}
