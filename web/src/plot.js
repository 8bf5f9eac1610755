// Live plot of a job's metrics events against the iteration number: area, ∫H² dA and the
// step time, each in its own panel with its own scale (they differ by orders of magnitude),
// on one <canvas>. The container's data-points attribute counts the points (tests read it).
// A job's last event repeats the last step: the returned surface re-evaluated one quadrature
// level finer (API.md "Offline use"); it is drawn as a separate diamond, not as an iteration.

const SERIES = [
  { label: 'area', value: (m) => m.area, colour: '#2458c6' },
  { label: '∫H² dA', value: (m) => m.willmore_energy, colour: '#c0392b' },
  { label: 'step time (ms)', value: (m) => (m.step > 0 && !m.final ? (m.seconds?.step ?? NaN) * 1000 : NaN), colour: '#7d8b99' },
];
const PAD = { left: 64, right: 12, top: 18, bottom: 22 };

export class MetricsPlot {
  constructor(container) {
    this.container = container;
    this.canvas = document.createElement('canvas');
    container.append(this.canvas);
    this.points = [];
    this.pending = false;
    new ResizeObserver(() => this.redraw()).observe(container);
  }

  clear() {
    this.points = [];
    this.redraw();
  }

  /** One metrics event (API.md "Live progress"); the same event again (a replay) replaces the old one. */
  add(metrics) {
    const key = (m) => `${m.step}:${m.quadrature_level}`;
    const i = this.points.findIndex((p) => key(p) === key(metrics));
    const final = i < 0 ? this.points.some((p) => p.step === metrics.step) : this.points[i].final;
    const point = { ...metrics, final };
    if (i >= 0) this.points[i] = point;
    else this.points.push(point);
    this.points.sort((a, b) => a.step - b.step || a.final - b.final);
    this.redraw();
  }

  /** Coalesces redraws to one per animation frame, so a replayed history of 1000 events is cheap. */
  redraw() {
    this.container.dataset.points = String(this.points.length);
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.draw();
    });
  }

  draw() {
    const { clientWidth: w, clientHeight: h } = this.container;
    const dpr = window.devicePixelRatio || 1;
    this.canvas.width = Math.max(1, Math.round(w * dpr));
    this.canvas.height = Math.max(1, Math.round(h * dpr));
    const g = this.canvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    g.font = '11px system-ui, sans-serif';
    if (!this.points.length) {
      g.fillStyle = '#647081';
      g.fillText('Metrics of each flow iteration appear here while a job runs.', PAD.left, h / 2);
      return;
    }
    const steps = this.points.map((p) => p.step);
    const x0 = Math.min(...steps), x1 = Math.max(x0 + 1, ...steps);
    const panelH = (h - PAD.bottom) / SERIES.length;
    const sx = (s) => PAD.left + ((s - x0) / (x1 - x0)) * (w - PAD.left - PAD.right);
    SERIES.forEach((series, k) => this.drawPanel(g, series, k * panelH, panelH, sx));
    // Shared x axis at the bottom.
    g.fillStyle = '#647081';
    g.textAlign = 'center';
    for (const s of ticks(x0, x1, 8)) if (Number.isInteger(s)) g.fillText(String(s), sx(s), h - 6);
    g.textAlign = 'left';
    g.fillText('iteration', 6, h - 6);
  }

  drawPanel(g, series, top, height, sx) {
    const { clientWidth: w } = this.container;
    const all = this.points.map((p) => [p.step, series.value(p), p]).filter(([, v]) => Number.isFinite(v));
    const pts = all.filter(([, , p]) => !p.final);
    const finals = all.filter(([, , p]) => p.final);
    const y0 = top + PAD.top, y1 = top + height - 4;
    g.strokeStyle = '#e3e6ea';
    g.strokeRect(PAD.left, y0, w - PAD.left - PAD.right, y1 - y0);
    g.fillStyle = series.colour;
    g.fillText(series.label, PAD.left + 4, top + 12);
    if (!all.length) return;
    let lo = Math.min(...all.map(([, v]) => v)), hi = Math.max(...all.map(([, v]) => v));
    if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) { lo -= 0.5 * Math.abs(lo || 1) * 1e-3; hi += 0.5 * Math.abs(hi || 1) * 1e-3; }
    const sy = (v) => y1 - ((v - lo) / (hi - lo)) * (y1 - y0);
    g.fillStyle = '#647081';
    g.textAlign = 'right';
    g.fillText(format(hi), PAD.left - 4, y0 + 8);
    g.fillText(format(lo), PAD.left - 4, y1);
    g.textAlign = 'left';
    const last = pts.at(-1);
    const final = finals.at(-1);
    g.fillStyle = series.colour;
    let note = last ? `${format(last[1])} at ${last[0]}` : '';
    if (final) note += `${note ? ' · ' : ''}final ◆ ${format(final[1])} (quadrature level ${final[2].quadrature_level})`;
    g.fillText(note, PAD.left + 100, top + 12);
    g.strokeStyle = series.colour;
    g.lineWidth = 1.6;
    g.beginPath();
    pts.forEach(([s, v], i) => (i ? g.lineTo(sx(s), sy(v)) : g.moveTo(sx(s), sy(v))));
    g.stroke();
    if (pts.length < 60) for (const [s, v] of pts) g.fillRect(sx(s) - 1.5, sy(v) - 1.5, 3, 3);
    for (const [s, v] of finals) {
      g.beginPath();
      g.moveTo(sx(s), sy(v) - 4); g.lineTo(sx(s) + 4, sy(v)); g.lineTo(sx(s), sy(v) + 4); g.lineTo(sx(s) - 4, sy(v));
      g.closePath();
      g.fill();
    }
  }
}

function ticks(lo, hi, count) {
  const raw = Math.max(1, (hi - lo) / count);  // iterations are whole numbers
  const magnitude = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * magnitude).find((s) => s >= raw);
  const out = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi; t += step) out.push(t);
  return out;
}

function format(v) {
  const a = Math.abs(v);
  return a !== 0 && (a < 1e-3 || a >= 1e5) ? v.toExponential(3) : v.toPrecision(6).replace(/\.?0+$/, '');
}
