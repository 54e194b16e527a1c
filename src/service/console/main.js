// The console's page: inputs by mode, the parameters form, the plan request and what is shown of
// its answer (drawing, legend, lists, numbers, timings, warnings), the key prompt, curl and downloads.

import { call, cellKey, curlCommand, json, whenKeyNeeded } from "./api.js";
import { createViewer, el } from "./draw.js";
import { showLists, showNumbers } from "./lists.js";
import { parametersOf, renderForm } from "./params.js";
import { startStatus } from "./status.js";

const $ = (id) => document.getElementById(id);

/** Each mode's endpoint and parts: [name, "image" | "text", required]; the first image is shown. */
const MODES = {
  plan: { path: "/v1/plan", parts: [["image", "image", true], ["mask", "image", false], ["background", "image", false]] },
  rgbd: { path: "/v1/plan/rgbd", parts: [["color", "image", true], ["depth", "image", true], ["camera", "text", true], ["background", "image", false]] },
  stereo: { path: "/v1/plan/stereo", parts: [["left", "image", true], ["right", "image", true], ["calibration", "text", true]] },
};

let openapi = null;
let mode = "plan";
let form = null;
let last = null; // {db, text, parts, mode}
let imageUrl = null;

function showParts() {
  const box = $("parts");
  box.replaceChildren();
  for (const [name, kind, required] of MODES[mode].parts) {
    const row = document.createElement("div");
    row.className = "part";
    const label = document.createElement("label");
    label.textContent = `${name}${required ? "" : " (optional)"}`;
    const file = document.createElement("input");
    file.type = "file";
    file.id = `part-${name}`;
    file.accept = kind === "image" ? "image/*,.pnm,.pgm,.ppm,.tif,.tiff" : ".json,.txt,.yaml,text/plain,application/json";
    label.htmlFor = file.id;
    row.append(label, file);
    if (kind === "text") {
      const text = document.createElement("textarea");
      text.id = `text-${name}`;
      text.rows = 2;
      text.placeholder = `or paste the ${name} here`;
      row.append(text);
    }
    box.append(row);
  }
  form = renderForm($("params"), parametersOf(openapi, MODES[mode].path));
}

/** The request's parts in order, or an Error naming the first missing one. */
function requestParts() {
  const parts = [];
  for (const [name, kind, required] of MODES[mode].parts) {
    const file = $(`part-${name}`).files[0];
    const text = kind === "text" ? $(`text-${name}`).value.trim() : "";
    if (file) parts.push([name, file]);
    else if (text) parts.push([name, text]);
    else if (required) throw new Error(`pick a file for \`${name}\``);
  }
  const params = form.values();
  if (Object.keys(params).length) parts.push(["params", JSON.stringify(params)]);
  return parts;
}

function dropFiles(files) {
  const images = MODES[mode].parts.filter(([, k]) => k === "image").map(([n]) => n);
  const texts = MODES[mode].parts.filter(([, k]) => k === "text").map(([n]) => n);
  for (const f of files) {
    const name = /\.(json|txt|ya?ml)$/i.test(f.name) ? texts.shift() : images.shift();
    if (!name) continue;
    const data = new DataTransfer();
    data.items.add(f);
    $(`part-${name}`).files = data.files;
  }
}

function setProblem(message) {
  $("problem").hidden = !message;
  $("problem").textContent = message || "";
}

async function plan() {
  let parts;
  try {
    parts = requestParts();
  } catch (e) {
    setProblem(e.message);
    return;
  }
  setProblem("");
  document.body.dataset.state = "planning";
  const body = new FormData();
  for (const [name, value] of parts) body.append(name, value);
  try {
    const response = await call(MODES[mode].path, { method: "POST", body });
    const text = await response.clone().text();
    const db = await json(response);
    last = { db, text, parts, mode };
    const shown = parts.find(([, v]) => v instanceof File)[1];
    if (imageUrl) URL.revokeObjectURL(imageUrl);
    imageUrl = URL.createObjectURL(shown);
    showResult(db);
    $("curl").value = curlCommand(location.origin + MODES[mode].path, parts);
    for (const id of ["copy-curl", "download-json", "download-png"]) $(id).disabled = false;
    document.body.dataset.state = "done";
  } catch (e) {
    setProblem(e.problem ? `${e.problem.status} ${e.problem.code}: ${e.problem.detail}` : e.message);
    document.body.dataset.state = "error";
  }
  showKeyState();
}

const viewer = createViewer($("view"), (kind, grasp, node) => {
  const title = `best ${node.dataset.rank} (object #${grasp.object})`;
  if (kind === "pointerenter") showNumbers($("grasp-info"), title, grasp, last.db.params);
  if (kind === "pointerleave") $("grasp-info").replaceChildren();
  if (kind === "click") {
    const was = node.classList.contains("pinned");
    document.querySelectorAll(".grasp.pinned").forEach((g) => g.classList.remove("pinned"));
    node.classList.toggle("pinned", !was);
    showNumbers($("pinned"), `pinned: ${title}`, was ? null : grasp, last.db.params);
  }
});

function showResult(db) {
  viewer.show(db, imageUrl);
  showLegend(db);
  showTimings(db.timings_ms);
  $("warnings").replaceChildren(
    ...db.warnings.map((w) => Object.assign(document.createElement("li"), {
      textContent: `${w.code}${w.object != null ? ` (object #${w.object})` : ""}: ${w.message}`,
    })),
  );
  for (const id of ["grasp-info", "pinned", "why"]) $(id).replaceChildren();
  const ui = {
    object: $("filter-object"), reason: $("filter-reason"), valid: $("valid-list"),
    rejected: $("rejected-list"), validCount: $("valid-count"), rejectedCount: $("rejected-count"),
  };
  showLists(ui, db, (grasp, object, button) => {
    document.querySelectorAll(".entries .picked").forEach((b) => b.classList.remove("picked"));
    button.classList.add("picked");
    viewer.highlight(grasp, object, db.params.finger_radius_px ?? 6);
    const title = grasp.reason ? `rejected: ${grasp.reason}` : "valid";
    showNumbers($("why"), `#${object.id} grasp ${grasp.id}, ${title}`, grasp, db.params);
  });
}

function showLegend(db) {
  const sum = (f) => db.objects.reduce((n, o) => n + f(o), 0);
  const two = db.params.fingers === 2;
  const items = [
    ["polygon", `objects: ${db.objects.length}`],
    ["segments", `segments: ${sum((o) => o.segments.length)}`],
    ["region", `grasping regions: ${sum((o) => o.regions.length)}`],
    ["excluded", `excluded segments: ${sum((o) => o.excluded_segments.length)}`],
    ["top", `best grasps: ${db.best.length} (cones, lines of action, focus, independent ranges${two ? ", jaws" : ""})`],
    ["count", `${two ? "pairs" : "triplets"}: ${two ? db.counts.pairs : db.counts.triplets}, valid ${db.counts.valid}, rejected ${db.counts.rejected}`],
  ];
  $("legend").replaceChildren(
    ...items.map(([cls, text]) => {
      const item = document.createElement("span");
      item.className = `legend-item ${cls}`;
      item.textContent = text;
      return item;
    }),
  );
}

function showTimings(timings) {
  const svg = $("timings");
  const stages = Object.entries(timings).filter(([k, v]) => k !== "total" && typeof v === "number");
  const top = Math.max(...stages.map(([, v]) => v), 1e-9);
  svg.setAttribute("height", stages.length * 16 + 16);
  svg.replaceChildren();
  stages.forEach(([stage, ms], i) => {
    el("text", { class: "bar-label", x: 0, y: i * 16 + 11 }, svg).textContent = stage;
    el("rect", { class: "bar", x: 70, y: i * 16 + 2, height: 11, width: Math.max(1, (ms / top) * 220) }, svg);
    el("text", { class: "bar-label", x: 74 + (ms / top) * 220, y: i * 16 + 11 }, svg).textContent = ms.toFixed(2);
  });
  el("text", { class: "bar-label", x: 0, y: stages.length * 16 + 12 }, svg).textContent =
    `total ${(timings.total ?? 0).toFixed(2)} ms`;
}

function download(blob, name) {
  const a = Object.assign(document.createElement("a"), { href: URL.createObjectURL(blob), download: name });
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

async function downloadOverlay() {
  const body = new FormData();
  for (const [name, value] of last.parts) body.append(name, value);
  const response = await call(`${MODES[last.mode].path}?format=png`, { method: "POST", body });
  if (!response.ok) return setProblem(`overlay: ${(await response.json().catch(() => ({}))).detail}`);
  download(await response.blob(), "overlay.png");
}

/** The clipboard API exists only on secure origins (https, loopback); elsewhere, the old copy. */
function copyCurl() {
  if (navigator.clipboard) return navigator.clipboard.writeText($("curl").value);
  $("curl").select();
  document.execCommand("copy");
}

function showKeyState() {
  $("key-state").textContent = cellKey() ? "cell key: set (this tab only)" : "";
}

whenKeyNeeded((detail) => new Promise((resolve) => {
  const box = $("key-form");
  box.hidden = false;
  $("key-why").textContent = detail;
  $("key-input").focus();
  box.onsubmit = (event) => {
    event.preventDefault();
    box.hidden = true;
    resolve($("key-input").value.trim() || null);
    $("key-input").value = "";
  };
}));

async function start() {
  openapi = await (await fetch("/openapi.json")).json();
  for (const button of document.querySelectorAll("#modes button")) {
    button.addEventListener("click", () => {
      mode = button.dataset.mode;
      document.querySelectorAll("#modes button").forEach((b) => b.classList.toggle("active", b === button));
      showParts();
    });
  }
  showParts();
  const drop = $("drop");
  drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
  drop.addEventListener("dragleave", () => drop.classList.remove("over"));
  drop.addEventListener("drop", (e) => {
    e.preventDefault();
    drop.classList.remove("over");
    dropFiles(e.dataTransfer.files);
  });
  $("plan-button").addEventListener("click", plan);
  $("copy-curl").addEventListener("click", copyCurl);
  $("download-json").addEventListener("click", () =>
    download(new Blob([last.text], { type: "application/json" }), "grasps.json"));
  $("download-png").addEventListener("click", downloadOverlay);
  showKeyState();
  startStatus({ plans: $("status-plans"), chart: $("status-chart"), cells: $("status-cells") });
  document.body.dataset.state = "ready";
}

start();
