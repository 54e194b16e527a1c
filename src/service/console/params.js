// The parameters form, made from the served /openapi.json: one field per query parameter of the
// operation, typed by its `x-graspd-value` schema (range, choices, default), its description as the
// tooltip. An empty field is left to the server's default.

/** The planning parameters of `path` in the document (without `format`). */
export function parametersOf(openapi, path) {
  const op = openapi.paths?.[path]?.post;
  return (op?.parameters || []).filter((p) => p.in === "query" && p["x-graspd-value"]);
}

function input(value) {
  if (value.enum || value.type === "boolean") {
    const select = document.createElement("select");
    const choices = value.enum || [true, false];
    select.append(new Option(`(${value.default ?? value.unset ?? "default"})`, ""));
    for (const c of choices) select.append(new Option(String(c), String(c)));
    return select;
  }
  const field = document.createElement("input");
  if (value.type === "number" || value.type === "integer") {
    field.type = "number";
    field.min = value.minimum;
    field.max = value.maximum;
    field.step = value.type === "integer" ? "1" : "any";
  } else {
    field.type = "text";
  }
  field.placeholder = value.default ?? value.unset ?? "";
  return field;
}

/** The typed value of a field, or undefined when it is empty. */
function read(value, text) {
  if (text === "") return undefined;
  if (value.type === "number" || value.type === "integer") return Number(text);
  if (value.type === "boolean") return text === "true";
  return value.enum && value.type === "integer" ? Number(text) : text;
}

/** Fill `container` with the fields of `parameters`; keeps values typed before by name. */
export function renderForm(container, parameters) {
  const kept = new Map([...container.querySelectorAll("[name]")].map((f) => [f.name, f.value]));
  container.replaceChildren();
  const fields = [];
  for (const p of parameters) {
    const value = p["x-graspd-value"];
    const field = input(value);
    field.name = p.name;
    field.id = `param-${p.name}`;
    field.value = kept.get(p.name) ?? "";
    const label = document.createElement("label");
    label.htmlFor = field.id;
    label.textContent = p.name;
    label.title = field.title = p.description || "";
    const row = document.createElement("div");
    row.className = "param";
    row.append(label, field);
    container.append(row);
    fields.push([field, value]);
  }
  return {
    /** The parameters set in the form, as the JSON `params` part takes them. */
    values() {
      const out = {};
      for (const [field, value] of fields) {
        const v = read(value, field.value.trim());
        if (v !== undefined) out[field.name] = v;
      }
      return out;
    },
  };
}
