// The flow and output fields of the job form, built from the job schema the server serves
// (/v1/schemas/job.schema.json): one input per property, its default shown, its description as
// the tooltip. Each field's wrapper carries data-field = the JSON pointer of its member, which is
// how API errors (problem `pointer`) find the field they concern (errors.js).
import { flowLabel } from './examples.js';

const HIDDEN_WITHOUT_FLOW = (pointer) => pointer !== '/flow/type' && pointer.startsWith('/flow/');

export class FlowFields {
  /**
   * @param {HTMLElement} container
   * @param {object} schema the job schema (JSON Schema 2020-12)
   * @param {string[]} availableFlows flow types this server can run (/v1/info `flows`)
   */
  constructor(container, schema, availableFlows) {
    this.container = container;
    this.inputs = new Map();  // pointer -> {input, schema}
    container.replaceChildren();
    const props = schema.properties ?? {};
    const flow = props.flow ?? { properties: {} };
    this.build(container, '/flow', flow, flow.default ?? {}, availableFlows);
    const level = props.output?.properties?.level;
    if (level) this.addField(container, '/output/level', level, props.output.default?.level, 'output level');
    this.typeInput = this.inputs.get('/flow/type')?.input;
    this.typeInput?.addEventListener('change', () => this.showForType());
  }

  build(parent, pointer, objectSchema, defaults, availableFlows) {
    for (const [name, prop] of Object.entries(objectSchema.properties ?? {})) {
      const p = `${pointer}/${name}`;
      const fallback = prop.default ?? defaults?.[name];
      if (prop.type === 'object') {
        const group = document.createElement('div');
        group.className = 'sub';
        group.dataset.field = p;
        const title = document.createElement('p');
        title.className = 'hint';
        title.textContent = name.replace(/_/g, ' ');
        title.title = prop.description ?? '';
        group.append(title);
        parent.append(group);
        this.build(group, p, prop, fallback ?? {}, availableFlows);
      } else {
        this.addField(parent, p, prop, fallback, name.replace(/_/g, ' '), availableFlows);
      }
    }
  }

  addField(parent, pointer, prop, fallback, labelText, availableFlows = []) {
    const field = document.createElement('div');
    field.className = 'field';
    field.dataset.field = pointer;
    const id = `f${pointer.replace(/\//g, '-')}`;
    const label = document.createElement('label');
    label.htmlFor = id;
    label.textContent = labelText;
    label.title = prop.description ?? '';
    let input;
    if (prop.enum) {
      input = document.createElement('select');
      for (const value of prop.enum) {
        const option = new Option(pointer === '/flow/type' ? flowLabel(value) : value, value);
        if (pointer === '/flow/type' && availableFlows.length && !availableFlows.includes(value)) {
          option.disabled = true;
          option.textContent += ' (not in this build)';
        }
        input.append(option);
      }
    } else if (prop.type === 'boolean') {
      input = document.createElement('input');
      input.type = 'checkbox';
    } else {
      input = document.createElement('input');
      input.type = 'number';
      input.step = 'any';
      // The schema's bounds are checked by the server, whose message then shows here;
      // the browser's own validation (min/max) would only say less.
    }
    input.id = id;
    input.name = pointer;
    input.title = prop.description ?? '';
    if (fallback === undefined && prop.type !== 'boolean' && !prop.enum) input.placeholder = 'auto';
    field.append(label, input);
    parent.append(field);
    this.inputs.set(pointer, { input, schema: prop, fallback });
    this.setValue(pointer, fallback);
  }

  setValue(pointer, value) {
    const entry = this.inputs.get(pointer);
    if (!entry) return;
    if (entry.input.type === 'checkbox') entry.input.checked = Boolean(value);
    else entry.input.value = value === undefined || value === null ? '' : String(value);
  }

  /** Fills every field from a job (an example), schema defaults where the job is silent. */
  setFromJob(job) {
    for (const [pointer, { fallback }] of this.inputs) {
      const value = pointer.split('/').slice(1).reduce((o, key) => (o == null ? undefined : o[key]), job);
      this.setValue(pointer, value ?? fallback);
    }
    this.showForType();
  }

  /** The `flow` and `output` members of the job; empty number fields are left out (server default). */
  read() {
    const job = {};
    for (const [pointer, { input, schema }] of this.inputs) {
      let value;
      if (input.type === 'checkbox') value = input.checked;
      else if (schema.enum) value = input.value;
      else if (input.value.trim() === '') continue;
      else value = Number(input.value);  // not-a-number reaches the server as null: its error names the field
      const keys = pointer.split('/').slice(1);
      let o = job;
      for (const key of keys.slice(0, -1)) o = o[key] ??= {};
      o[keys.at(-1)] = Number.isNaN(value) ? null : value;
    }
    return job;
  }

  /** Flow parameters mean nothing for type none (the limit surface only): hidden then. */
  showForType() {
    const none = this.typeInput?.value === 'none';
    for (const [pointer, { input }] of this.inputs) {
      if (HIDDEN_WITHOUT_FLOW(pointer)) input.closest('.field').hidden = none;
    }
    for (const group of this.container.querySelectorAll('.sub')) group.hidden = none;
  }

  get flowType() { return this.typeInput?.value ?? 'none'; }
}
