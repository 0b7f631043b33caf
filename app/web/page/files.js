// The exported site's files, fetched with a clear error when one is missing.
import { PageError } from "./state.js";

export async function fetchOk(name) {
  const response = await fetch(name);
  if (!response.ok) throw new PageError(`${name}: ${response.status} ${response.statusText} (is this an exported site?)`);
  return response;
}

// A file of this site by a relative name: nothing of another origin, no
// data: or blob: URL, nothing outside the site's folder.
export function siteFile(name) {
  const url = new URL(name, location.href), base = new URL(".", location.href);
  if (url.origin !== location.origin || !/^https?:$/.test(url.protocol) || !url.pathname.startsWith(base.pathname)) {
    throw new PageError(`${name}: replay= takes the name of a file of this site`);
  }
  return url.href;
}
