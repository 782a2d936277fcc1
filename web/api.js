// Calls to the dcr API with the page's bearer token; errors as RFC 9457 problems.

export const TOKEN_KEY = 'dcr.token';

export class ApiError extends Error {
  constructor(status, problem, retryAfter) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
    this.retryAfter = retryAfter;
  }
}

export function token() {
  return localStorage.getItem(TOKEN_KEY) || '';
}

function authHeaders(extra = {}) {
  const headers = { ...extra };
  if (token()) headers.Authorization = `Bearer ${token()}`;
  return headers;
}

/** fetch with the bearer token; a non-2xx answer throws an ApiError carrying its problem. */
export async function call(path, options = {}) {
  let response;
  try {
    response = await fetch(path, { ...options, headers: authHeaders(options.headers) });
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, { title: 'Network error', detail: `the server did not answer (${e.message})` });
  }
  if (response.ok) return response;
  let problem;
  try {
    problem = await response.json();
  } catch {
    problem = { title: response.statusText || 'Error', detail: `HTTP ${response.status}` };
  }
  throw new ApiError(response.status, problem, response.headers.get('Retry-After'));
}

export async function callJson(path, options) {
  return (await call(path, options)).json();
}

export const jobPath = (id, rest = '') => `/v1/jobs/${encodeURIComponent(id)}${rest}`;
