// API problems (RFC 9457) shown where they belong: next to the field whose JSON pointer the
// problem names (the element with the longest data-field prefix of the pointer, or one a
// resolver supplies, e.g. a curve's row), else in the form's general error box.

/**
 * @param {object} problem {title, detail, status, pointer?}
 * @param {{root: HTMLElement, general: HTMLElement, resolve?: (pointer: string) => HTMLElement|null}} where
 * @returns {HTMLElement} the element the message was put in
 */
export function showProblem(problem, { root, general, resolve }) {
  const message = problem.detail ? `${problem.detail}` : problem.title;
  const target = problem.pointer ? fieldFor(problem.pointer, root, resolve) : null;
  if (!target) {
    general.hidden = false;
    general.textContent = problem.pointer ? `${problem.title} at ${problem.pointer}: ${message}` : `${problem.title}: ${message}`;
    return general;
  }
  const error = document.createElement('p');
  error.className = 'field-error';
  error.setAttribute('role', 'alert');
  error.dataset.pointer = problem.pointer;
  error.textContent = `${problem.title}${pointerTail(problem.pointer, target)}: ${message}`;
  target.append(error);
  target.querySelector('input, select, textarea')?.classList.add('invalid');
  target.scrollIntoView?.({ block: 'nearest' });
  return target;
}

/** Removes every message showProblem() added. */
export function clearProblems({ root, general }) {
  for (const e of root.querySelectorAll('.field-error')) e.remove();
  for (const e of root.querySelectorAll('.invalid')) e.classList.remove('invalid');
  general.hidden = true;
  general.textContent = '';
}

function fieldFor(pointer, root, resolve) {
  const parts = pointer.split('/');
  for (let n = parts.length; n > 1; --n) {
    const prefix = parts.slice(0, n).join('/');
    const found = resolve?.(prefix) ?? root.querySelector(`[data-field="${CSS.escape(prefix)}"]`);
    if (found && !found.hidden) return found;
  }
  return null;
}

/** " (at /mesh/faces/17)" when the field is coarser than the pointer, so the index is not lost. */
function pointerTail(pointer, target) {
  return target.dataset.field === pointer ? '' : ` (at ${pointer})`;
}
