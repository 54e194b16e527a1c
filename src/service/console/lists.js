// The valid and rejected lists of every object, filtered by object and by reason, and the numbers
// of one grasp: why a rejected one has no grasp (its reason, its contacts, the distances between
// them) and how good a valid one is.

const fmt = (x) => (typeof x === "number" ? (Number.isInteger(x) ? String(x) : x.toFixed(3)) : String(x));
const point = (p) => `(${p.map((v) => v.toFixed(1)).join(", ")})`;

/** The numbers of a grasp as rows [label, text]. */
export function graspNumbers(grasp, params) {
  const rows = [["regions", grasp.regions.join(", ")]];
  if (grasp.reason) rows.push(["reason", grasp.reason]);
  for (const [k, v] of Object.entries(grasp.quality || {})) rows.push([k, fmt(v)]);
  if (grasp.focus) rows.push(["focus", point(grasp.focus)]);
  grasp.contacts.forEach((c, i) => {
    const range = c.independent_range_px ? ` range [${c.independent_range_px.map(fmt).join(", ")}]` : "";
    rows.push([`contact ${i + 1}`, `region ${c.region} at ${point(c.point)}, beta ${fmt(c.beta_px)} px${range}`]);
  });
  const c = grasp.contacts;
  const gaps = [];
  for (let i = 0; i < c.length; i++) {
    for (let j = i + 1; j < c.length; j++) {
      gaps.push(`${i + 1}-${j + 1}: ${Math.hypot(c[i].point[0] - c[j].point[0], c[i].point[1] - c[j].point[1]).toFixed(1)}`);
    }
  }
  rows.push(["contact distances, px", gaps.join(", ")]);
  rows.push(["friction (mu)", fmt(params.friction)]);
  rows.push(["finger_radius_px", fmt(params.finger_radius_px)]);
  if (params.max_hand_span_px != null) rows.push(["max_hand_span_px", fmt(params.max_hand_span_px)]);
  if (params.max_opening_px != null) rows.push(["max_opening_px", fmt(params.max_opening_px)]);
  return rows;
}

/** Fill `box` with a title and the rows of a grasp. */
export function showNumbers(box, title, grasp, params) {
  box.replaceChildren();
  if (!grasp) return;
  const h = document.createElement("h4");
  h.textContent = title;
  const dl = document.createElement("dl");
  for (const [k, v] of graspNumbers(grasp, params)) {
    const dt = document.createElement("dt");
    dt.textContent = k;
    const dd = document.createElement("dd");
    dd.textContent = v;
    dl.append(dt, dd);
  }
  box.append(h, dl);
}

function option(select, value, text) {
  select.append(new Option(text, value));
}

/**
 * The lists of `db` in `ui` (its select and list elements); `onPick(grasp, object, item)` hears a
 * click on an entry.
 */
export function showLists(ui, db, onPick) {
  ui.object.replaceChildren();
  option(ui.object, "", `all (${db.objects.length})`);
  for (const o of db.objects) option(ui.object, String(o.id), `#${o.id}`);
  const reasons = {};
  for (const o of db.objects) {
    for (const [r, n] of Object.entries(o.counts.rejected_by_reason)) reasons[r] = (reasons[r] || 0) + n;
  }
  ui.reason.replaceChildren();
  option(ui.reason, "", "all");
  for (const [r, n] of Object.entries(reasons)) option(ui.reason, r, `${r} (${n})`);

  const fill = () => {
    const only = ui.object.value === "" ? null : Number(ui.object.value);
    const reason = ui.reason.value;
    const objects = db.objects.filter((o) => only === null || o.id === only);
    const entry = (list, grasp, object, text) => {
      const li = document.createElement("li");
      const button = document.createElement("button");
      button.type = "button";
      button.textContent = text;
      button.dataset.object = object.id;
      button.dataset.id = grasp.id;
      button.addEventListener("click", () => onPick(grasp, object, button));
      li.append(button);
      list.append(li);
    };
    ui.valid.replaceChildren();
    ui.rejected.replaceChildren();
    let valid = 0;
    let rejected = 0;
    for (const o of objects) {
      for (const g of o.grasps.valid) {
        entry(ui.valid, g, o, `#${o.id} grasp ${g.id} [${g.regions}] score ${fmt(g.quality.score)}`);
      }
      valid += o.counts.valid;
      for (const g of o.grasps.rejected.filter((g) => !reason || g.reason === reason)) {
        entry(ui.rejected, g, o, `#${o.id} ${g.id} [${g.regions}] ${g.reason}`);
      }
      rejected += reason ? o.counts.rejected_by_reason[reason] || 0 : o.counts.rejected;
    }
    ui.validCount.textContent = `${ui.valid.children.length} listed of ${valid}`;
    ui.rejectedCount.textContent = `${ui.rejected.children.length} listed of ${rejected}`;
  };
  ui.object.onchange = fill;
  ui.reason.onchange = fill;
  fill();
}
