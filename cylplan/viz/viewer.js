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
      resolve(module.exports);
    };
    model.on("msg:custom", onBundle);
    model.send({ type: "need-bundle" });
  });
  return window.__cylplanMeshCat;
}

async function render({ model, el }) {
  const frame = document.createElement("div");
  frame.className = "cylplan-viewer";
  frame.style.position = "relative"; // meshcat appends its control panel to the pane's parent
  frame.style.width = "100%";
  frame.style.height = `${model.get("height")}px`;
  const pane = document.createElement("div");
  pane.style.width = "100%";
  pane.style.height = "100%";
  frame.appendChild(pane);
  el.appendChild(frame);

  const MeshCat = await loadMeshCat(model);
  const viewer = new MeshCat.Viewer(pane);
  const setSize = viewer.set_3d_pane_size.bind(viewer);
  // meshcat sizes itself from the window; size it from the pane instead.
  viewer.set_3d_pane_size = (w, h) => setSize(w ?? pane.clientWidth, h ?? pane.clientHeight);
  const target = model.get("camera_target");
  viewer.controls.target.set(target[0], target[1], target[2]);
  viewer.controls.update();
  const observer = new ResizeObserver(() => viewer.set_3d_pane_size());
  observer.observe(pane);
  let applied = 0;
  const onCommands = (msg, buffers) => {
    if (!msg || msg.type !== "commands") return;
    for (const buffer of buffers) {
      viewer.handle_command_bytearray(bytesOf(buffer));
      applied += 1;
    }
    frame.dataset.commandsApplied = String(applied);
  };
  model.on("msg:custom", onCommands);
  model.on("change:height", () => { frame.style.height = `${model.get("height")}px`; });
  model.send({ type: "ready" }); // the kernel answers with the whole compacted scene
  return () => {
    model.off("msg:custom", onCommands);
    observer.disconnect();
    viewer.animate = () => {}; // ends meshcat's requestAnimationFrame loop
    viewer.renderer.dispose();
    viewer.renderer.forceContextLoss();
  };
}

export default { render };
