// The status panel: /healthz (plans running, queued, slots) and /metrics (Prometheus text, parsed
// here) every few seconds: requests per second by cell (a small chart) and plan latency
// percentiles by cell from the graspd_plan_duration_seconds histogram.

import { el } from "./draw.js";

/** Prometheus text as [{name, labels, value}]. */
export function parseMetrics(text) {
  const samples = [];
  for (const line of text.split("\n")) {
    const m = /^([a-zA-Z_:][\w:]*)(?:\{(.*)\})?\s+(\S+)/.exec(line);
    if (!m || line.startsWith("#")) continue;
    const labels = {};
    for (const [, k, v] of (m[2] || "").matchAll(/(\w+)="((?:[^"\\]|\\.)*)"/g)) labels[k] = v;
    samples.push({ name: m[1], labels, value: Number(m[3]) });
  }
  return samples;
}

/** The q-quantile of cumulative buckets [[le, count]] (linear within a bucket), seconds. */
export function quantile(buckets, q) {
  const sorted = [...buckets].sort((a, b) => a[0] - b[0]);
  const total = sorted.at(-1)?.[1] || 0;
  if (!total) return null;
  let [lo, below] = [0, 0];
  for (const [le, count] of sorted) {
    if (count >= q * total) {
      if (!Number.isFinite(le)) return lo;
      return lo + ((le - lo) * (q * total - below)) / Math.max(count - below, 1);
    }
    [lo, below] = [le, count];
  }
  return lo;
}

const byCell = (samples, name) => {
  const out = {};
  for (const s of samples.filter((s) => s.name === name)) {
    // The front door labels requests outside /v1/ (this page, probes, scrapes) with cell "-".
    const cell = s.labels.cell === "-" ? "(no key needed)" : s.labels.cell;
    out[cell] = (out[cell] || 0) + s.value;
  }
  return out;
};

export function startStatus(ui, everyMs = 3000) {
  const history = [];
  let last = null;
  const tick = async () => {
    try {
      const health = await (await fetch("/healthz")).json();
      ui.plans.textContent = `${health.plans_running} running, ${health.plans_queued} queued, ${health.plan_slots} slots · v${health.version}`;
      const samples = parseMetrics(await (await fetch("/metrics")).text());
      const now = performance.now();
      const totals = byCell(samples, "graspd_http_requests_total");
      const rates = {};
      if (last) {
        for (const [cell, n] of Object.entries(totals)) rates[cell] = ((n - (last.totals[cell] || 0)) * 1000) / (now - last.at);
      }
      last = { at: now, totals };
      history.push(rates);
      if (history.length > 40) history.shift();
      drawTable(ui.cells, samples, rates);
      drawChart(ui.chart, history);
    } catch (e) {
      ui.plans.textContent = `status unavailable: ${e.message}`;
    }
  };
  tick();
  return setInterval(tick, everyMs);
}

function drawTable(table, samples, rates) {
  const buckets = {};
  for (const s of samples.filter((s) => s.name === "graspd_plan_duration_seconds_bucket")) {
    (buckets[s.labels.cell] ||= []).push([s.labels.le === "+Inf" ? Infinity : Number(s.labels.le), s.value]);
  }
  const rows = [["cell", "req/s", "p50 ms", "p90 ms", "p99 ms"]];
  const cells = new Set([...Object.keys(rates), ...Object.keys(buckets)]);
  for (const cell of [...cells].sort()) {
    const ms = (q) => {
      const v = buckets[cell] && quantile(buckets[cell], q);
      return v == null ? "–" : (v * 1000).toFixed(1);
    };
    rows.push([cell, (rates[cell] ?? 0).toFixed(2), ms(0.5), ms(0.9), ms(0.99)]);
  }
  table.replaceChildren();
  rows.forEach((cells, i) => {
    const tr = table.insertRow();
    for (const c of cells) {
      const td = document.createElement(i ? "td" : "th");
      td.textContent = c;
      tr.append(td);
    }
  });
}

function drawChart(svg, history) {
  const w = Number(svg.getAttribute("width"));
  const h = Number(svg.getAttribute("height"));
  const cells = [...new Set(history.flatMap((r) => Object.keys(r)))].sort();
  const top = Math.max(0.1, ...history.flatMap((r) => Object.values(r)));
  svg.replaceChildren();
  el("rect", { class: "chart-frame", width: w, height: h }, svg);
  cells.forEach((cell, k) => {
    const points = history.map((r, i) => `${(i * w) / 39},${h - 2 - ((r[cell] || 0) / top) * (h - 4)}`);
    el("polyline", { class: `rate series-${k % 4}`, points: points.join(" ") }, svg).append(
      Object.assign(el("title"), { textContent: cell }),
    );
  });
  el("text", { class: "chart-label", x: 2, y: 10 }, svg).textContent = `${top.toFixed(2)} req/s`;
}
