// Client of the Subflow HTTP API (shared/spec/API.md): every call goes through request(), which
// adds the optional API key and turns error responses into ApiError carrying the RFC 9457
// problem, so the page can show `detail` next to the field its `pointer` names.
import { openEventStream } from './event_stream.js';

export class ApiError extends Error {
  /** @param {object} problem RFC 9457 problem details ({type, title, status, detail, pointer?}) */
  constructor(problem) {
    super(problem.detail ? `${problem.title}: ${problem.detail}` : problem.title);
    this.problem = problem;
    this.status = problem.status;
  }
}

/** A problem for failures that never reached the server (network, CORS, DNS). */
function networkProblem(url, error) {
  return {
    type: 'about:blank', title: 'Cannot reach the server', status: 0,
    detail: `${url}: ${error.message}. Is \`subflow serve\` running, and does it allow this origin (--cors-origins)?`,
  };
}

async function problemOf(response) {
  const text = await response.text();
  try {
    const body = JSON.parse(text);
    if (body && typeof body === 'object' && body.title) return { status: response.status, ...body };
  } catch { /* not JSON: fall through */ }
  return { type: 'about:blank', title: `HTTP ${response.status} ${response.statusText}`, status: response.status, detail: text.slice(0, 300) };
}

export class ApiClient {
  /**
   * @param {{baseUrl?: string, apiKey?: string}} options baseUrl: the server when it is not this
   *   page's origin (then the server must allow this origin with --cors-origins).
   */
  constructor({ baseUrl = '', apiKey = '' } = {}) {
    this.baseUrl = baseUrl.replace(/\/+$/, '');
    this.apiKey = apiKey;
  }

  url(path) { return new URL(this.baseUrl + path, window.location.href).href; }

  headers(extra = {}) {
    return this.apiKey ? { ...extra, Authorization: `Bearer ${this.apiKey}` } : extra;
  }

  /** fetch() of an API path; resolves to the Response when it is 2xx, else throws ApiError. */
  async request(path, { method = 'GET', body, headers = {}, signal } = {}) {
    const url = this.url(path);
    let response;
    try {
      response = await fetch(url, { method, body, headers: this.headers(headers), signal });
    } catch (error) {
      if (error.name === 'AbortError') throw error;
      throw new ApiError(networkProblem(url, error));
    }
    if (!response.ok) throw new ApiError(await problemOf(response));
    return response;
  }

  async json(path, options) { return (await this.request(path, options)).json(); }

  info() { return this.json('/v1/info'); }
  schema(name) { return this.json(`/v1/schemas/${encodeURIComponent(name)}`); }
  status(id) { return this.json(`/v1/jobs/${id}`); }
  metrics(id) { return this.json(`/v1/jobs/${id}/metrics`); }
  cancel(id) { return this.json(`/v1/jobs/${id}`, { method: 'DELETE' }); }

  /** POST /v1/jobs; resolves to the job status (202). */
  submit(job) {
    return this.json('/v1/jobs', {
      method: 'POST', body: JSON.stringify(job), headers: { 'Content-Type': 'application/json' },
    });
  }

  /** The result file as an ArrayBuffer (format glb|gltf|obj, surface limit|control, level 0..6). */
  async result(id, { format = 'glb', surface = 'limit', level } = {}) {
    const query = new URLSearchParams({ format, surface });
    if (level !== undefined && level !== null) query.set('level', String(level));
    return (await this.request(`/v1/jobs/${id}/result?${query}`)).arrayBuffer();
  }

  /**
   * Follows the job's event stream (history first, then live): onEvent(type, data, id) for
   * `state`, `metrics` and `done`; the stream is closed after `done`. Returns {close()}.
   */
  events(id, { onEvent, onError }) {
    return openEventStream(this.url(`/v1/jobs/${id}/events`), { headers: this.headers(), onEvent, onError });
  }
}
