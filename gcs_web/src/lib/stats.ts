/** Percentiles over a bounded window of samples (render latency, frame times). */

export function percentile(values: readonly number[], p: number): number | null {
  if (values.length === 0) return null;
  const sorted = [...values].sort((a, b) => a - b);
  // Nearest-rank: the smallest value with at least p % of the samples at or below it.
  const rank = Math.ceil((p / 100) * sorted.length);
  return sorted[Math.min(sorted.length, Math.max(1, rank)) - 1];
}

export class SampleWindow {
  private readonly buf: number[] = [];
  private next = 0;
  count = 0;

  constructor(private readonly size: number) {}

  push(v: number): void {
    this.count += 1;
    if (this.buf.length < this.size) this.buf.push(v);
    else {
      this.buf[this.next] = v;
      this.next = (this.next + 1) % this.size;
    }
  }

  /** The kept samples, oldest first. */
  values(): number[] {
    return [...this.buf.slice(this.next), ...this.buf.slice(0, this.next)];
  }

  p(p: number): number | null {
    return percentile(this.buf, p);
  }

  clear(): void {
    this.buf.length = 0;
    this.next = 0;
    this.count = 0;
  }
}
