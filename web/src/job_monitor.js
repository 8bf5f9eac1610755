// Follows one job: its event stream feeds the plot and the state badge, the cancel button
// DELETEs it, and `done` hands the final status on. A job opened by id (?job=ID) replays its
// whole history the same way, since the stream sends the history first (API.md).

const FINAL = new Set(['succeeded', 'failed', 'cancelled']);

export class JobMonitor {
  /**
   * @param {{client: import('./api.js').ApiClient, plot: import('./plot.js').MetricsPlot,
   *          badge: HTMLElement, cancelButton: HTMLButtonElement,
   *          onDone: (status: object) => void, onError: (error: Error) => void}} parts
   */
  constructor(parts) {
    Object.assign(this, parts);
    this.cancelButton.addEventListener('click', () => this.cancel());
    this.setState('idle', 'no job');
  }

  follow(id) {
    this.stop();
    this.id = id;
    this.plot.clear();
    this.setState('queued');
    this.stream = this.client.events(id, {
      onEvent: (type, data) => this.onEvent(id, type, data),
      onError: (error) => { if (id === this.id) this.onError(error); },
    });
  }

  onEvent(id, type, data) {
    if (id !== this.id) return;  // a stream of a job the page has moved away from
    if (type === 'metrics') this.plot.add(data);
    else if (type === 'state') this.setState(data.state);
    else if (type === 'done') {
      this.setState(data.state);
      this.stream = null;
      this.onDone(data);
    }
  }

  async cancel() {
    if (!this.id) return;
    this.cancelButton.disabled = true;
    try {
      const status = await this.client.cancel(this.id);
      this.setState(status.state);  // the stream's own state and done events follow
    } catch (error) {
      this.onError(error);
    }
  }

  stop() {
    this.stream?.close();
    this.stream = null;
  }

  setState(state, text = state) {
    this.state = state;
    this.badge.dataset.state = state;
    this.badge.textContent = text;
    this.cancelButton.disabled = !this.id || FINAL.has(state) || state === 'idle';
  }
}
