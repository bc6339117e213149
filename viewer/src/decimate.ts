// Decimation for drawing only: the data used by the scene, the cursor and the legends stays full.

/**
 * Min/max bucket decimation of aligned series (one shared x) to at most `maxPoints` x-samples.
 * Each bucket emits two samples at the bucket's first and last x; every series takes its minimum
 * and maximum there in the order they occur, so spikes and envelopes survive at any zoom-out.
 */
export function decimateMinMax(
  x: ArrayLike<number>,
  ys: ArrayLike<number>[],
  maxPoints = 2000,
): { x: number[]; ys: (number | null)[][] } {
  const n = x.length;
  const clean = (v: number) => (Number.isFinite(v) ? v : null);
  if (n <= maxPoints) {
    return { x: Array.from(x), ys: ys.map((y) => Array.from(y, clean)) };
  }
  const buckets = Math.max(1, Math.floor(maxPoints / 2));
  const size = n / buckets;
  const ox: number[] = [];
  const oys: (number | null)[][] = ys.map(() => []);
  for (let b = 0; b < buckets; b++) {
    const a = Math.floor(b * size);
    const e = Math.min(n, Math.floor((b + 1) * size));
    if (e <= a) continue;
    ox.push(x[a], x[e - 1]);
    for (let s = 0; s < ys.length; s++) {
      const y = ys[s];
      let lo = Infinity;
      let hi = -Infinity;
      let ilo = -1;
      let ihi = -1;
      for (let i = a; i < e; i++) {
        const v = y[i];
        if (!Number.isFinite(v)) continue;
        if (v < lo) {
          lo = v;
          ilo = i;
        }
        if (v > hi) {
          hi = v;
          ihi = i;
        }
      }
      if (ilo < 0) oys[s].push(null, null);
      else if (ilo <= ihi) oys[s].push(lo, hi);
      else oys[s].push(hi, lo);
    }
  }
  return { x: ox, ys: oys };
}

/** Indices for a polyline of at most `maxPoints` vertices by stride, always keeping the last sample. */
export function strideIndices(n: number, maxPoints: number): Int32Array {
  if (n <= maxPoints) return Int32Array.from({ length: n }, (_, i) => i);
  const step = Math.ceil(n / (maxPoints - 1));
  const m = Math.floor((n - 1) / step) + 1;
  const hasLast = (m - 1) * step === n - 1;
  const out = new Int32Array(hasLast ? m : m + 1);
  for (let k = 0; k < m; k++) out[k] = k * step;
  if (!hasLast) out[m] = n - 1;
  return out;
}
