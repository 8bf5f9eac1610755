// A job's Server-Sent Events stream (API.md "Live progress"). Without an API key it is a plain
// EventSource, which reconnects by itself with Last-Event-ID. EventSource cannot send an
// Authorization header, so with a key the same stream is read through fetch() and parsed here
// (WHATWG HTML §9.2 event stream format), resuming with Last-Event-ID after a dropped connection.

const EVENT_TYPES = ['state', 'metrics', 'done'];
const MAX_RETRIES = 5;
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/**
 * @param {string} url absolute URL of /v1/jobs/{id}/events
 * @param {{headers: object, onEvent: (type: string, data: object, id: string) => void,
 *          onError: (error: Error) => void}} handlers
 * @returns {{close: () => void}}
 */
export function openEventStream(url, { headers = {}, onEvent, onError }) {
  return headers.Authorization ? fetchStream(url, headers, onEvent, onError) : eventSource(url, onEvent, onError);
}

function eventSource(url, onEvent, onError) {
  const source = new EventSource(url);
  for (const type of EVENT_TYPES) {
    source.addEventListener(type, (e) => {
      if (type === 'done') source.close();  // the server ends the stream; do not reconnect
      onEvent(type, JSON.parse(e.data), e.lastEventId);
    });
  }
  // A closed source after an error means the server refused the stream (404, 401, ...);
  // while CONNECTING, EventSource is retrying on its own.
  source.onerror = () => {
    if (source.readyState === EventSource.CLOSED) onError(new Error(`the event stream ${url} was refused`));
  };
  return { close: () => source.close() };
}

function fetchStream(url, headers, onEvent, onError) {
  const controller = new AbortController();
  let lastId = '';
  let done = false;

  const dispatch = (block) => {
    let type = 'message', id = null;
    const data = [];
    for (const line of block.split('\n')) {
      if (line === '' || line.startsWith(':')) continue;
      const colon = line.indexOf(':');
      const field = colon < 0 ? line : line.slice(0, colon);
      const value = colon < 0 ? '' : line.slice(colon + 1).replace(/^ /, '');
      if (field === 'event') type = value;
      else if (field === 'data') data.push(value);
      else if (field === 'id') id = value;
    }
    if (id !== null) lastId = id;
    if (!data.length || !EVENT_TYPES.includes(type)) return;
    if (type === 'done') done = true;
    onEvent(type, JSON.parse(data.join('\n')), lastId);
  };

  (async () => {
    for (let attempt = 0; !done && attempt <= MAX_RETRIES; ++attempt) {
      try {
        const h = { ...headers, Accept: 'text/event-stream' };
        if (lastId) h['Last-Event-ID'] = lastId;
        const response = await fetch(url, { headers: h, signal: controller.signal, cache: 'no-store' });
        if (!response.ok) throw Object.assign(new Error(`the event stream answered ${response.status}`), { fatal: true });
        const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
        let buffer = '';
        for (;;) {
          const { value, done: end } = await reader.read();
          if (end) break;
          buffer += value.replace(/\r\n?/g, '\n');
          let cut;
          while ((cut = buffer.indexOf('\n\n')) >= 0) {
            dispatch(buffer.slice(0, cut));
            buffer = buffer.slice(cut + 2);
          }
        }
        attempt = -1;  // a stream that was read to its end is not a failed attempt
        if (!done) await sleep(500);
      } catch (error) {
        if (controller.signal.aborted) return;
        if (error.fatal || attempt === MAX_RETRIES) return onError(error);
        await sleep(500 * (attempt + 1));
      }
    }
  })();
  return { close: () => controller.abort() };
}
