/** Spacing of the offline map grid: a 1-2-5 step about 150 px apart at this zoom, degrees. */
export function gridSpacingDeg(zoom: number, tileSizePx = 256, targetPx = 150): number {
  const degPerPx = 360 / (tileSizePx * 2 ** zoom);
  const raw = degPerPx * targetPx;
  const exp = Math.floor(Math.log10(raw));
  const base = 10 ** exp;
  const nice = [1, 2, 5, 10].find((m) => m * base >= raw) ?? 10;
  return nice * base;
}
