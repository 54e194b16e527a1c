// The plan drawn over its image in SVG, from the database JSON: per object its polygon, numbered
// segments, grasping regions, excluded segments and id; the scene's best grasps with cones, lines
// of action, focus, independent ranges (and jaws with two fingers). Wheel zooms, dragging pans.

const NS = "http://www.w3.org/2000/svg";

export function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.append(node);
  return node;
}

const pts = (points) => points.map((p) => p.join(",")).join(" ");
const add = (a, b, s = 1) => [a[0] + s * b[0], a[1] + s * b[1]];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1]];
const norm = (v) => Math.hypot(v[0], v[1]) || 1;

/** The point at `beta` px along a region (the measure of `beta_px` and `independent_range_px`). */
function along(region, beta) {
  const dir = sub(region.end, region.start);
  return add(region.start, dir, beta / (region.length_px || norm(dir)));
}

function drawObject(layer, object) {
  const g = el("g", { class: "object", "data-object": object.id }, layer);
  el("polygon", { class: "polygon", points: pts(object.contour.vertices) }, g);
  const excluded = new Map(object.excluded_segments.map((e) => [e.segment, e.reason]));
  for (const s of object.segments) {
    const reason = excluded.get(s.id);
    if (reason) {
      const line = el("line", { class: `excluded ${reason}`, x1: s.start[0], y1: s.start[1], x2: s.end[0], y2: s.end[1] }, g);
      el("title", {}, line).textContent = `segment ${s.id}: excluded (${reason})`;
    }
    const mid = [(s.start[0] + s.end[0]) / 2, (s.start[1] + s.end[1]) / 2];
    const at = add(mid, s.inward_normal, -7);
    const label = el("text", { class: "segment-id", x: at[0], y: at[1] }, g);
    label.textContent = s.id;
  }
  for (const r of object.regions) {
    const line = el("line", { class: "region", x1: r.start[0], y1: r.start[1], x2: r.end[0], y2: r.end[1] }, g);
    el("title", {}, line).textContent = `region ${r.id} (segment ${r.segment}), ${r.length_px.toFixed(1)} px`;
  }
  const [x0, y0] = object.bbox;
  const id = el("text", { class: "object-id", x: x0, y: y0 - 4 }, g);
  id.textContent = `#${object.id}`;
}

/** One grasp as an SVG group; `object` holds its regions. */
export function drawGrasp(layer, grasp, object, fingerRadius, cls) {
  const g = el("g", { class: `grasp ${cls}` }, layer);
  const regions = new Map(object.regions.map((r) => [r.id, r]));
  const contacts = grasp.contacts;
  for (const c of contacts) {
    el("polygon", { class: "cone", points: pts([c.cone.apex, c.cone.left, c.cone.right]) }, g);
  }
  if (grasp.focus) {
    for (const c of contacts) {
      el("line", { class: "action", x1: c.point[0], y1: c.point[1], x2: grasp.focus[0], y2: grasp.focus[1] }, g);
    }
    el("circle", { class: "focus", cx: grasp.focus[0], cy: grasp.focus[1], r: 3 }, g);
  }
  for (const c of contacts) {
    const region = regions.get(c.region);
    if (region && c.independent_range_px) {
      const [a, b] = c.independent_range_px.map((beta) => along(region, beta));
      el("line", { class: "range", x1: a[0], y1: a[1], x2: b[0], y2: b[1] }, g);
    }
    el("circle", { class: "contact", cx: c.point[0], cy: c.point[1], r: 2.5 }, g);
  }
  if (contacts.length === 2) drawJaws(g, contacts, fingerRadius);
  return g;
}

/** A parallel jaw's pads: at each contact two finger radii wide, three long behind it. */
function drawJaws(g, [a, b], r) {
  for (const [c, other] of [[a, b], [b, a]]) {
    const u = sub(other.point, c.point).map((v) => v / norm(sub(other.point, c.point)));
    const across = [-u[1] * r, u[0] * r];
    const back = add(c.point, u, -3 * r);
    const corners = [add(c.point, across), add(c.point, across, -1), add(back, across, -1), add(back, across)];
    el("polygon", { class: "jaw", points: pts(corners) }, g);
  }
}

/** The viewer of one SVG element. `onGrasp(kind, grasp, node)` hears hover, leave and click. */
export function createViewer(svg, onGrasp) {
  let box = { x: 0, y: 0, w: 1, h: 1 };
  let full = box;
  const apply = () => svg.setAttribute("viewBox", `${box.x} ${box.y} ${box.w} ${box.h}`);
  const toImage = (event) => {
    const rect = svg.getBoundingClientRect();
    const s = Math.max(box.w / rect.width, box.h / rect.height);
    const ox = (rect.width * s - box.w) / 2;
    const oy = (rect.height * s - box.h) / 2;
    return [box.x - ox + (event.clientX - rect.left) * s, box.y - oy + (event.clientY - rect.top) * s, s];
  };
  svg.addEventListener("wheel", (event) => {
    event.preventDefault();
    const [x, y] = toImage(event);
    const k = Math.exp(Math.sign(event.deltaY) * 0.15);
    box = { x: x - (x - box.x) * k, y: y - (y - box.y) * k, w: box.w * k, h: box.h * k };
    apply();
  }, { passive: false });
  let drag = null;
  svg.addEventListener("pointerdown", (event) => {
    drag = { x: event.clientX, y: event.clientY, box, moved: false };
  });
  svg.addEventListener("pointermove", (event) => {
    if (!drag || !(event.buttons & 1)) return;
    const s = toImage(event)[2];
    const dx = event.clientX - drag.x;
    const dy = event.clientY - drag.y;
    if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
    box = { ...drag.box, x: drag.box.x - dx * s, y: drag.box.y - dy * s };
    apply();
  });
  svg.addEventListener("pointerup", () => setTimeout(() => (drag = null)));
  svg.addEventListener("dblclick", () => { box = full; apply(); });

  let highlight = null;
  return {
    /** Draw `db` over the picture at `imageUrl` (null: none the browser can show). */
    show(db, imageUrl) {
      const { width, height } = db.image;
      full = box = { x: 0, y: 0, w: width, h: height };
      apply();
      svg.replaceChildren();
      el("rect", { class: "backdrop", width, height }, svg);
      if (imageUrl) el("image", { href: imageUrl, width, height }, svg);
      const objects = el("g", { id: "objects" }, svg);
      db.objects.forEach((o) => drawObject(objects, o));
      const grasps = el("g", { id: "best" }, svg);
      const r = db.params.finger_radius_px ?? 6;
      // Last rank first, so that the top grasp is drawn over the others.
      [...db.best].reverse().forEach((grasp, i) => {
        const rank = db.best.length - i;
        const object = db.objects.find((o) => o.id === grasp.object);
        const g = drawGrasp(grasps, grasp, object, r, rank === 1 ? "top" : "other");
        g.dataset.rank = rank;
        for (const kind of ["pointerenter", "pointerleave", "click"]) {
          g.addEventListener(kind, () => (kind !== "click" || !drag?.moved) && onGrasp(kind, grasp, g));
        }
      });
      highlight = el("g", { id: "highlight" }, svg);
    },
    /** Draw one listed grasp (valid or rejected) on its own layer, or clear it. */
    highlight(grasp, object, fingerRadius) {
      highlight?.replaceChildren();
      if (grasp) drawGrasp(highlight, grasp, object, fingerRadius, grasp.reason ? "rejected" : "chosen");
    },
  };
}
