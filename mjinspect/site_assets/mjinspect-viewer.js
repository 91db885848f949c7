// The 3D view of a task page tied to its tables (mjinspect site build).
//
// A row of the joint, actuator, observation or action table whose body is known holds, in its
// first cell, <span class="mji-body" data-mji-body="LABEL" data-mji-table="KIND" id="…">. The
// page's GLB names every material by the label of the body it belongs to (one material per body
// and colour), so:
//   - pointing at such a row lights up its body: the emissive factor of the body's materials,
//     through model-viewer's scene-graph API (viewer.model.materials);
//   - clicking a body in the view (viewer.materialFromPoint) lists its rows in the panel under
//     the view (.mji-viewer-rows), as links to the rows.
// Names come from the model: they are compared as strings and shown as text nodes, never parsed
// as HTML.

const HIGHLIGHT = [0.1, 0.55, 1.0]; // emissive blue: visible on the tans, greys and oranges of most models
const DRAG = 6; // pixels the pointer may move between press and release for a click
const TABLES = {observation: "observation", action: "action", joint: "joint", actuator: "actuator"};

function rowsByBody() {
  const rows = new Map();
  for (const mark of document.querySelectorAll("span.mji-body[data-mji-body]")) {
    const tr = mark.closest("tr");
    if (!tr) continue;
    const body = mark.dataset.mjiBody;
    tr.dataset.mjiBody = body;
    tr.classList.add("mji-linked");
    if (!rows.has(body)) rows.set(body, []);
    rows.get(body).push({tr, mark});
  }
  return rows;
}

function rowText(tr, mark) {
  const cells = [...tr.cells].map((c) => c.textContent.trim());
  const kind = TABLES[mark.dataset.mjiTable] || mark.dataset.mjiTable;
  return `${kind} ${cells[0] || ""}${cells.length > 1 ? ": " + cells[1] : ""}`;
}

function start(viewer) {
  const panel = document.querySelector(".mji-viewer-rows");
  const rows = rowsByBody();
  const original = new Map(); // material → its own emissive factor
  let pointed = null; // the body of the row under the pointer
  let picked = null; // the body last clicked in the view

  const materialsOf = (body) =>
    body === null || !viewer.model ? [] : viewer.model.materials.filter((m) => m.name === body);

  function paint() {
    if (!viewer.model) return;
    const lit = pointed !== null ? pointed : picked;
    for (const m of viewer.model.materials) {
      if (!original.has(m)) original.set(m, [...m.emissiveFactor]);
      m.setEmissiveFactor(m.name === lit && lit !== null ? HIGHLIGHT : original.get(m));
    }
    viewer.dataset.mjiLit = lit === null ? "" : lit;
  }

  for (const [body, list] of rows) {
    for (const {tr} of list) {
      tr.addEventListener("pointerenter", () => {
        pointed = body;
        paint();
      });
      tr.addEventListener("pointerleave", () => {
        if (pointed === body) pointed = null;
        paint();
      });
    }
  }

  function list(body) {
    panel.replaceChildren();
    if (body === null) {
      panel.hidden = true;
      return;
    }
    const title = document.createElement("p");
    const name = document.createElement("code");
    name.textContent = body;
    const found = rows.get(body) || [];
    title.append(
      found.length ? "Rows of body " : "No row of the tables below belongs to body ",
      name,
      found.length ? ` (${found.length}):` : ".",
    );
    panel.append(title);
    if (found.length) {
      const ul = document.createElement("ul");
      for (const {tr, mark} of found) {
        const li = document.createElement("li");
        const a = document.createElement("a");
        a.href = "#" + mark.id;
        a.textContent = rowText(tr, mark);
        li.append(a);
        ul.append(li);
      }
      panel.append(ul);
    }
    panel.hidden = false;
  }

  let down = null;
  viewer.addEventListener("pointerdown", (e) => {
    down = [e.clientX, e.clientY];
  });
  viewer.addEventListener("click", (e) => {
    if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) > DRAG) return;
    const material = viewer.materialFromPoint(e.clientX, e.clientY);
    picked = material ? material.name : null;
    paint();
    list(picked);
  });
  viewer.addEventListener("load", paint);
  if (viewer.loaded) paint();
}

customElements.whenDefined("model-viewer").then(() => {
  for (const viewer of document.querySelectorAll("model-viewer.mji-viewer")) start(viewer);
});
