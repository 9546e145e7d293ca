// A run's tags and note, edited in place on its page: tags as chips (Enter or a comma adds one,
// x removes it), the note as free text saved on demand. Both go to PATCH /api/v1/runs/ID and
// what the API refuses is shown with the field it names.
import { h, toast } from './dom.js';
import { api, ApiError } from './api.js';

export function annotationPanel(run) {
  let tags = [...(run.tags || [])];
  const chips = h('div', { class: 'tags', 'data-testid': 'run-tags' });
  const input = h('input', { type: 'text', maxlength: '40', placeholder: 'add a tag', class: 'narrow-tag', 'aria-label': 'add a tag', 'data-testid': 'tag-input' });
  const tagError = h('span', { class: 'field-error', role: 'alert', 'data-testid': 'tag-error' });
  const note = h('textarea', { rows: 2, maxlength: '4000', placeholder: 'Why this run, what it showed…', 'aria-label': 'note', 'data-testid': 'note-input' });
  note.value = run.note || '';
  const saveNote = h('button', { type: 'button', class: 'small', 'data-testid': 'note-save' }, 'Save note');
  const noteError = h('span', { class: 'field-error', role: 'alert', 'data-testid': 'note-error' });

  function drawChips() {
    chips.replaceChildren(...tags.map((t) => {
      const x = h('button', { type: 'button', class: 'tag', title: `remove the tag ${t}`, 'aria-label': `remove tag ${t}`, 'data-tag': t }, t, h('span', { class: 'remove', 'aria-hidden': 'true' }, '×'));
      x.addEventListener('click', () => saveTags(tags.filter((y) => y !== t)));
      return x;
    }));
  }

  async function saveTags(next) {
    tagError.textContent = '';
    try {
      const updated = await api.annotateRun(run.id, { tags: next });
      tags = updated.tags;
      drawChips();
      return true;
    } catch (err) {
      tagError.textContent = err instanceof ApiError && err.field ? `${err.field}: ${err.message}` : err.message;
      return false;
    }
  }

  input.addEventListener('keydown', async (ev) => {
    if (ev.key !== 'Enter' && ev.key !== ',') return;
    ev.preventDefault();
    const t = input.value.trim();
    if (!t) return;
    if (await saveTags([...tags, t])) input.value = '';
  });
  saveNote.addEventListener('click', async () => {
    noteError.textContent = '';
    saveNote.disabled = true;
    try {
      await api.annotateRun(run.id, { note: note.value });
      toast('Note saved');
    } catch (err) {
      noteError.textContent = err instanceof ApiError && err.field ? `${err.field}: ${err.message}` : err.message;
    } finally {
      saveNote.disabled = false;
    }
  });
  drawChips();
  return h('div', { class: 'annotations' },
    h('div', { class: 'row' }, h('span', { class: 'small muted' }, 'tags'), chips, input, tagError),
    h('div', { class: 'note-box' }, note, h('div', { class: 'row' }, saveNote, noteError)));
}
