// cylplan's notebook viewer: meshcat's own viewer bundle, fed over the widget's comm.
// No port, no server, no iframe: it works wherever ipywidgets work.

function bytesOf(buffer) {
  // Buffers arrive as DataView (JupyterLab) or ArrayBuffer; meshcat wants a Uint8Array.
  if (buffer instanceof ArrayBuffer) return new Uint8Array(buffer);
  return new Uint8Array(buffer.buffer, buffer.byteOffset, buffer.byteLength);
}

function loadMeshCat(model) {
  // The 850 kB bundle is fetched once per page from the kernel, never stored in the notebook.
  if (window.__cylplanMeshCat) return window.__cylplanMeshCat;
  window.__cylplanMeshCat = new Promise((resolve) => {
    const onBundle = (msg, buffers) => {
      if (!msg || msg.type !== "bundle") return;
      model.off("msg:custom", onBundle);
      const source = new TextDecoder().decode(bytesOf(buffers[0]));
      const module = { exports: {} };
      // Passing module/exports (and no define) makes the UMD wrapper take its CommonJS branch.
      new Function("module", "exports", "define", source)(module, module.exports, undefined);
      disposeMaterialsAfterTheNextFrame(module.exports.THREE);
      resolve(module.exports);
    };
    model.on("msg:custom", onBundle);
    model.send({ type: "need-bundle" });
  });
  return window.__cylplanMeshCat;
}

// three.js deletes a shader program when the last material drawn with it is disposed, and meshcat disposes
// an object's material as it replaces the object. So each replan's new path compiled the path's shader
// again: in software WebGL about 15 ms of the GPU process's time per frame, per move of a drag. Materials
// given up are disposed after the next frame instead, when their successors already hold the program.
// (window.cylplanDisposeMaterialsAtOnce = true restores three.js's way: the drag benchmark's baseline.)
function disposeMaterialsAfterTheNextFrame(THREE) {
  const proto = THREE.Material.prototype;
  const dispose = proto.dispose;
  const waiting = new Set();
  proto.dispose = function () {
    if (window.cylplanDisposeMaterialsAtOnce) return dispose.call(this);
    waiting.add(this);
  };
  THREE.disposeWaitingMaterials = () => {
    for (const material of waiting) dispose.call(material);
    waiting.clear();
  };
  THREE.materialsWaitingDisposal = () => waiting.size; // for the browser tests
}

function softwareWebGL() {
  try {
    const gl = document.createElement("canvas").getContext("webgl");
    const info = gl && gl.getExtension("WEBGL_debug_renderer_info");
    const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
    gl && gl.getExtension("WEBGL_lose_context")?.loseContext(); // give the probe's context back at once
    return /swiftshader|llvmpipe|software/i.test(name);
  } catch (error) {
    return false;
  }
}

function overlay(frame, className, css) {
  const div = document.createElement("div");
  div.className = className;
  div.style.cssText = css;
  frame.appendChild(div);
  return div;
}

function drawLegend(box, rows) {
  // rows: [[label, CSS colour], ...]; built with textContent, never innerHTML.
  box.replaceChildren();
  box.style.display = rows.length ? "block" : "none";
  for (const [label, colour] of rows) {
    const row = document.createElement("div");
    const swatch = document.createElement("span");
    // a dark border: a light swatch (white, yellow) stays distinct from the legend's white background
    swatch.style.cssText = `display:inline-block;width:12px;height:12px;margin-right:6px;` +
      `vertical-align:-1px;border-radius:2px;border:1px solid #333;box-sizing:border-box;background:${colour}`;
    row.appendChild(swatch);
    row.appendChild(document.createTextNode(label));
    box.appendChild(row);
  }
}

const VIEWER_STYLE = `
.cylplan-viewer > .dg { display: none !important; } /* meshcat's own control panel: the explorer has its controls */
.cylplan-viewer:focus-visible { outline: 3px solid #0072b2; outline-offset: 2px; }
.cylplan-described { position: absolute; width: 1px; height: 1px; overflow: hidden; clip: rect(0 0 0 0);
  white-space: nowrap; }`;

function addStyleOnce() {
  if (document.getElementById("cylplan-viewer-style")) return;
  const style = document.createElement("style");
  style.id = "cylplan-viewer-style";
  style.textContent = VIEWER_STYLE;
  document.head.appendChild(style);
}

const ICON_NAMES = { "fa-play": "play", "fa-pause": "pause", "fa-stop": "stop", "fa-retweet": "repeat" };

function nameControls(root) {
  // ipywidgets' sliders draw their label beside a handle that has no accessible name: give it the label's;
  // its Play widget's buttons are icons alone: name each after its icon.
  for (const button of root.querySelectorAll(".widget-play button, button.jupyter-button")) {
    if (button.textContent.trim() || button.getAttribute("aria-label")) continue;
    const icon = [...(button.querySelector("i")?.classList || [])].find((c) => ICON_NAMES[c]);
    if (icon) button.setAttribute("aria-label", ICON_NAMES[icon]);
  }
  for (const slider of root.querySelectorAll(".widget-slider")) {
    const label = slider.querySelector(".widget-label");
    const text = label ? label.textContent.trim() : "";
    if (!text) continue;
    for (const handle of slider.querySelectorAll('[role="slider"]')) {
      if (handle.getAttribute("aria-label") !== text) handle.setAttribute("aria-label", text);
    }
  }
}

async function render({ model, el }) {
  addStyleOnce();
  const frame = document.createElement("div");
  frame.className = "cylplan-viewer";
  // A named, described, focusable figure: the description (from the kernel) follows the scene.
  const description = document.createElement("div");
  description.className = "cylplan-described";
  // one counter for the page: anywidget may load this module once per widget
  window.__cylplanDescribed = (window.__cylplanDescribed || 0) + 1;
  description.id = `cylplan-described-${window.__cylplanDescribed}`;
  description.setAttribute("aria-live", "polite");
  const describe = () => { description.textContent = model.get("description"); };
  frame.setAttribute("role", "group");
  frame.setAttribute("aria-roledescription", "3-D view");
  frame.setAttribute("aria-label", model.get("title"));
  frame.setAttribute("aria-describedby", description.id);
  frame.setAttribute("data-lm-suppress-shortcuts", "true");
  frame.tabIndex = 0;
  frame.style.position = "relative"; // meshcat appends its control panel to the pane's parent
  frame.style.width = "100%";
  frame.style.height = `${model.get("height")}px`;
  frame.style.overflow = "hidden";
  const pane = document.createElement("div");
  pane.style.width = "100%";
  pane.style.height = "100%";
  frame.appendChild(pane);
  el.appendChild(frame);
  el.appendChild(description);
  describe();
  const legend = overlay(frame, "cylplan-legend",
    "position:absolute;left:8px;top:8px;font:12px/1.5 sans-serif;color:#222;" +
    "background:rgba(255,255,255,0.85);padding:4px 8px;border-radius:4px;pointer-events:none");
  const labels = overlay(frame, "cylplan-labels", "position:absolute;inset:0;pointer-events:none;overflow:hidden");
  const hint = overlay(frame, "cylplan-hint",
    "position:absolute;right:8px;bottom:8px;font:11px sans-serif;color:#333;" +
    "background:rgba(255,255,255,0.8);padding:2px 6px;border-radius:4px;pointer-events:none");
  // A notebook saved with its widgets and reopened with a new kernel (the next day) has this view's
  // state but no kernel object behind it to draw it: say so in words instead of an empty frame.
  const stale = overlay(frame, "cylplan-stale",
    "position:absolute;inset:0;display:none;align-items:center;justify-content:center;text-align:center;" +
    "font:15px/1.5 sans-serif;color:#222;background:#f4f6f9;padding:24px;z-index:2");
  stale.setAttribute("role", "status");
  stale.textContent = "This 3-D view is drawn by the notebook's kernel, which has not sent it yet. " +
    "If the kernel is busy, wait; if this notebook was reopened (its kernel is new), run this cell " +
    "again (or Run All) to bring the view back.";
  let sceneArrived = false;
  const staleTimer = setTimeout(() => { if (!sceneArrived) stale.style.display = "flex"; }, 8000);

  const MeshCat = await loadMeshCat(model);
  // Without a GPU (software WebGL: SwiftShader, llvmpipe) 4x antialiasing makes every frame cost
  // over 100 ms and a drag stutters; there, draw without it.
  let renderer;
  if (softwareWebGL()) {
    renderer = new MeshCat.THREE.WebGLRenderer({ antialias: false, alpha: true });
    pane.appendChild(renderer.domElement);
  }
  // meshcat's own loop asks for every animation frame while the page is open, and so keeps the page busy
  // with nothing to draw: a page of idle views held a tenth of a core in software WebGL. Frames are asked
  // for here only when there is something to draw: the view marked dirty (a command, the camera, a size),
  // an animation playing, the labels to place.
  const viewer = new MeshCat.Viewer(pane, false, renderer);
  let alive = true;
  let frameAsked = false;
  let applied = 0, drawnFor = 0; // batches of commands applied, and the count the last frame drawn showed
  // A message posted in a frame's task is handled after it, once the frame's commit is done.
  const afterCommit = new MessageChannel();
  afterCommit.port1.onmessage = (event) => { frame.dataset.commandsDrawn = String(event.data); };
  const drawFrame = () => {
    frameAsked = false;
    if (!alive) return;
    frame.dataset.framesDrawn = String(Number(frame.dataset.framesDrawn || 0) + 1); // for the browser tests
    viewer.animator.update(); // a playing animation marks the view dirty, which asks for the next frame
    if (viewer.needs_render) viewer.render();
    MeshCat.THREE.disposeWaitingMaterials();
    placeLabels();
    if (drawnFor !== applied) {
      drawnFor = applied;
      afterCommit.port2.postMessage(applied); // the batches this frame shows are marked drawn after its commit
    }
  };
  const askFrame = () => {
    if (frameAsked || !alive) return;
    frameAsked = true;
    requestAnimationFrame(drawFrame);
  };
  const markDirty = viewer.set_dirty.bind(viewer);
  viewer.set_dirty = () => { markDirty(); askFrame(); };
  const play = viewer.animator.play.bind(viewer.animator);
  viewer.animator.play = (...args) => { const played = play(...args); askFrame(); return played; };
  frame.dataset.antialias = renderer ? "off" : "on";
  frame.dataset.resolution = "full";
  frame.cylplanViewer = viewer; // for the browser tests
  const setSize = viewer.set_3d_pane_size.bind(viewer);
  // meshcat sizes itself from the window; size it from the pane instead.
  viewer.set_3d_pane_size = (w, h) => setSize(w ?? pane.clientWidth, h ?? pane.clientHeight);
  const aim = () => {
    const target = model.get("camera_target");
    viewer.controls.target.set(target[0], target[1], target[2]);
    viewer.controls.update();
    viewer.set_dirty();
  };
  aim();

  // The wheel scrolls the page until the view is clicked (or Ctrl/Shift is held); leaving the view ends it.
  const engage = (on) => {
    viewer.controls.enableZoom = on;
    hint.textContent = on ? "wheel: zoom · drag: turn · right-drag: pan · keys: arrows turn, + − zoom"
      : "click the view to zoom with the wheel (or Tab to it: arrows turn, + − zoom)";
    frame.dataset.zoomEngaged = on ? "1" : "0";
  };
  engage(false);
  pane.addEventListener("pointerdown", () => engage(true));
  cylplanKeyCamera(viewer, frame, MeshCat.THREE);
  // The explorer's sliders sit beside this view in its output area. A view may be rendered before it is
  // put into the page (the module already loaded, as for a second notebook in the same Lab), so the
  // output area is looked for once the view is in the document.
  const sliders = new MutationObserver(() => nameControls(outputArea()));
  const outputArea = () => el.closest(".jp-OutputArea-output, .output_subarea") || el.parentElement || el;
  const watchControls = () => {
    if (!el.isConnected) {
      if (alive) requestAnimationFrame(watchControls);
      return;
    }
    nameControls(outputArea());
    sliders.observe(outputArea(), { childList: true, subtree: true });
  };
  watchControls();
  frame.addEventListener("pointerleave", () => engage(false));
  pane.addEventListener("wheel", (event) => {
    if (event.ctrlKey || event.shiftKey) engage(true);
  }, { capture: true, passive: true });

  // Labels: world points (metres) projected into the pane when the camera, the pane or the labels changed
  // (not every frame: writing styles each frame costs a layout per frame), then laid out so that no label
  // overlaps another or the legend: each, from the top, moves down below whatever it would overlap.
  let labelItems = [];
  let placedFor = "";
  const buildLabels = () => {
    labels.replaceChildren();
    labelItems = model.get("labels").map((item) => {
      const span = document.createElement("span");
      span.textContent = item.text;
      span.style.cssText = "position:absolute;transform:translate(-50%,-100%);font:bold 13px sans-serif;" +
        `color:${item.colour || "#111"};background:rgba(255,255,255,0.8);padding:0 4px;border-radius:3px;` +
        "white-space:nowrap";
      labels.appendChild(span);
      return { span, position: item.position, edge: Boolean(item.edge) };
    });
    placedFor = "";
    askFrame();
  };
  const overlaps = (a, b) => a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
  const LABEL_GAP = 6; // px between a label and its point: a marker's top half stays in view
  // The sizes the key reads are kept by a ResizeObserver: reading them here would force a layout every frame.
  let paneWidth = pane.clientWidth, paneHeight = pane.clientHeight, legendHeight = legend.offsetHeight;
  const placeLabels = () => {
    const w = paneWidth, h = paneHeight;
    const key = `${w}x${h}:${legendHeight}:${labelItems.length}:` + viewer.camera.matrixWorld.elements.join(",");
    if (key === placedFor) return;
    placedFor = key;
    const shown = [];
    for (const item of labelItems) {
      // meshcat's scene root turns its z-up world into three.js's y-up one: apply it, then project.
      const p = viewer.camera.position.clone().set(item.position[0], item.position[1], item.position[2]);
      p.applyMatrix4(viewer.scene.matrixWorld).project(viewer.camera);
      const visible = p.z < 1 && Math.abs(p.x) < 1.1 && Math.abs(p.y) < 1.1;
      // An "edge" label whose point is out of view stays at the view's edge, on the side where the point is.
      const edge = !visible && item.edge;
      item.span.style.display = visible || edge ? "block" : "none";
      if (visible) shown.push({ item, x: ((p.x + 1) / 2) * w, y: ((1 - p.y) / 2) * h, named: true });
      if (edge) {
        const s = (p.z < 1 ? 1 : -1) / Math.max(Math.abs(p.x), Math.abs(p.y), 1e-9);
        const ex = Math.max(-0.8, Math.min(0.8, p.x * s)), ey = Math.max(-0.8, Math.min(0.8, p.y * s));
        shown.push({ item, x: ((ex + 1) / 2) * w, y: ((1 - ey) / 2) * h, named: false });
      }
    }
    const taken = legend.style.display === "none" ? [] : [{ x0: legend.offsetLeft, y0: legend.offsetTop,
      x1: legend.offsetLeft + legend.offsetWidth, y1: legend.offsetTop + legend.offsetHeight }];
    shown.sort((a, b) => a.y - b.y);
    for (const { item, x, y, named } of shown) {
      const sw = item.span.offsetWidth, sh = item.span.offsetHeight;
      const cx = Math.max(sw / 2 + 4, Math.min(w - sw / 2 - 4, x)); // the whole label inside the view
      const box = { x0: cx - sw / 2, x1: cx + sw / 2, y0: y - LABEL_GAP - sh, y1: y - LABEL_GAP };
      // The point a label names stays uncovered: the label sits above it, or wholly below it when pushed.
      const point = named ? { x0: x - LABEL_GAP, x1: x + LABEL_GAP, y0: y - LABEL_GAP, y1: y + LABEL_GAP } : null;
      for (let tries = 0; tries < taken.length + 2; tries += 1) {
        const hit = taken.find((b) => overlaps(b, box)) || (point && overlaps(point, box) ? point : null);
        if (!hit) break;
        const down = hit.y1 - box.y0 + 1;
        box.y0 += down;
        box.y1 += down;
      }
      item.span.style.left = `${cx}px`;
      item.span.style.top = `${box.y1}px`;
      item.span.dataset.moved = box.y1 > y - LABEL_GAP + 0.5 ? "1" : "0";
      item.span.dataset.point = named ? `${x},${y}` : "";
      taken.push(box);
    }
    frame.dataset.labelsPlaced = String(Number(frame.dataset.labelsPlaced || 0) + 1);
  };
  buildLabels();
  drawLegend(legend, model.get("legend"));
  askFrame();

  const observer = new ResizeObserver(() => {
    paneWidth = pane.clientWidth;
    paneHeight = pane.clientHeight;
    legendHeight = legend.offsetHeight;
    viewer.set_3d_pane_size(); // which marks the view dirty
  });
  observer.observe(pane);
  observer.observe(legend);
  // Without a GPU every frame is drawn in software, and a drag sends a batch of commands per move: while
  // batches keep coming (within SHARP_AFTER_MS of each other) draw at half resolution, a quarter of the
  // pixels, then sharp again once they stop. With a GPU nothing changes.
  const SHARP_AFTER_MS = 250;
  let lastBatch = -Infinity, sharpTimer = null;
  const sharp = () => {
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    viewer.set_3d_pane_size();
    viewer.set_dirty();
    frame.dataset.resolution = "full";
  };
  const interactive = () => {
    if (!renderer) return;
    const now = performance.now();
    if (now - lastBatch < SHARP_AFTER_MS && frame.dataset.resolution !== "half") {
      renderer.setPixelRatio(0.5 * (window.devicePixelRatio || 1));
      viewer.set_3d_pane_size();
      frame.dataset.resolution = "half";
    }
    lastBatch = now;
    if (frame.dataset.resolution !== "half") return; // a single move was drawn sharp: nothing to redraw
    clearTimeout(sharpTimer);
    sharpTimer = setTimeout(sharp, SHARP_AFTER_MS);
  };
  const onCommands = (msg, buffers) => {
    if (!msg || msg.type !== "commands") return;
    sceneArrived = true;
    clearTimeout(staleTimer);
    stale.style.display = "none";
    interactive();
    for (const buffer of buffers) {
      viewer.handle_command_bytearray(bytesOf(buffer));
      applied += 1;
    }
    frame.dataset.commandsApplied = String(applied);
  };
  model.on("msg:custom", onCommands);
  model.on("change:height", () => { frame.style.height = `${model.get("height")}px`; });
  model.on("change:camera_target", aim);
  model.on("change:labels", buildLabels);
  model.on("change:legend", () => { drawLegend(legend, model.get("legend")); askFrame(); });
  model.on("change:description", describe);
  model.on("change:title", () => frame.setAttribute("aria-label", model.get("title")));
  model.send({ type: "ready" }); // the kernel answers with the whole compacted scene
  return () => {
    alive = false;
    clearTimeout(staleTimer);
    clearTimeout(sharpTimer);
    model.off("msg:custom", onCommands);
    observer.disconnect();
    sliders.disconnect();
    MeshCat.THREE.disposeWaitingMaterials();
    afterCommit.port1.close();
    viewer.renderer.dispose();
    viewer.renderer.forceContextLoss();
  };
}

export default { render };
