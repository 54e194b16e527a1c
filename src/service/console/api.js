// Calls to this server: the cell key (kept in this tab's sessionStorage only), asked for when a
// /v1/ call answers 401, and the curl command of a request.

const KEY = "graspd.key";
let askKey = null;

export const cellKey = () => sessionStorage.getItem(KEY);

/** `ask(detail)` resolves to the key the user typed (or null to give up). */
export function whenKeyNeeded(ask) {
  askKey = ask;
}

/** fetch() with the bearer key on /v1/; a 401 asks for a key and tries again with it. */
export async function call(path, init = {}) {
  for (;;) {
    const headers = new Headers(init.headers);
    const key = cellKey();
    if (key && path.startsWith("/v1/")) headers.set("Authorization", `Bearer ${key}`);
    const response = await fetch(path, { ...init, headers });
    if (response.status !== 401 || !askKey) return response;
    const problem = await response.clone().json().catch(() => ({}));
    const typed = await askKey(problem.detail || "this server needs a cell key");
    if (!typed) return response;
    sessionStorage.setItem(KEY, typed);
  }
}

/** The answer's JSON, or an Error carrying the problem document. */
export async function json(response) {
  const body = await response.json().catch(() => null);
  if (response.ok && body) return body;
  const error = new Error(body?.detail || `${response.status} ${response.statusText}`);
  error.problem = body;
  throw error;
}

const shellQuote = (s) => `'${String(s).replace(/'/g, `'\\''`)}'`;

/** A file name as curl -F reads it: quoted when it holds a separator. */
const curlFile = (name) => (/[;,"\\]/.test(name) ? `"${name.replace(/["\\]/g, "\\$&")}"` : name);

/**
 * The curl command of a multipart request: `parts` are [name, File | string] in order; the key, when
 * the page has one, is the placeholder $GRASPD_API_KEY (never the key itself).
 */
export function curlCommand(url, parts) {
  const words = ["curl", "-sS", "--fail-with-body"];
  if (cellKey()) words.push("-H", '"Authorization: Bearer $GRASPD_API_KEY"');
  for (const [name, value] of parts) {
    const field = value instanceof File ? `${name}=@${curlFile(value.name)}` : `${name}=${value}`;
    words.push(value instanceof File ? "-F" : "--form-string", shellQuote(field));
  }
  words.push(shellQuote(url));
  return words.join(" ");
}
