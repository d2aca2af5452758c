// dexteleop Quest page: streams WebXR hand tracking to the server (message format v1,
// documented in dexteleop/tracking/quest/quest_message.py) and shows the
// robot's head-camera image with per-fingertip force bars in the headset.
"use strict";
(function () {
  const PROTOCOL_VERSION = 1;
  const JOINTS = [
    "wrist", "thumb-metacarpal", "thumb-phalanx-proximal", "thumb-phalanx-distal", "thumb-tip",
  ];
  for (const f of ["index-finger", "middle-finger", "ring-finger", "pinky-finger"]) {
    for (const b of ["metacarpal", "phalanx-proximal", "phalanx-intermediate", "phalanx-distal", "tip"]) {
      JOINTS.push(f + "-" + b);
    }
  }
  const N = JOINTS.length; // 25
  const MAX_BUFFERED = 256 * 1024; // drop frames rather than queue latency on a slow link

  const params = new URLSearchParams(location.search);
  const token = params.get("token") || "";
  const statusEl = document.getElementById("status");
  const button = document.getElementById("enter");

  // Visible to tests and to the browser console.
  const stats = (window.dexteleop = {
    connected: false, connects: 0, sent: 0, dropped: 0, xrFrames: 0, images: 0,
    feedback: null, refused: false, lastError: "", xrUnavailable: null,
  });

  // ---------------------------------------------------------------- WebSocket
  let ws = null;
  let retryMs = 500;
  let takeover = new URLSearchParams(location.search).get("takeover") === "1";
  function clientId() {
    let id = sessionStorage.getItem("dexteleop_client");
    if (!id) {
      id = Math.random().toString(36).slice(2) + Date.now().toString(36);
      sessionStorage.setItem("dexteleop_client", id);
    }
    return id;
  }
  function connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const sock = new WebSocket(proto + "//" + location.host + "/ws?token=" + encodeURIComponent(token));
    sock.binaryType = "arraybuffer";
    let opened = false;
    sock.onopen = () => {
      opened = true; ws = sock; retryMs = 500; stats.connected = true; stats.refused = false; stats.connects++;
      // One operator per session: the id survives reloads of this tab (not other tabs);
      // ?takeover=1 asks to replace the page that owns the session.
      sock.send(JSON.stringify({ v: PROTOCOL_VERSION, type: "hello", agent: navigator.userAgent,
        hand_tracking: true, client: clientId(), takeover: takeover }));
      takeover = false;
      showStatus();
    };
    sock.onmessage = (ev) => {
      if (typeof ev.data === "string") {
        try {
          const m = JSON.parse(ev.data);
          if (m.v === PROTOCOL_VERSION && m.type === "feedback") { stats.feedback = m; hudDirty = true; }
        } catch (e) { stats.lastError = String(e); }
      } else {
        stats.images++;
        createImageBitmap(new Blob([ev.data], { type: "image/jpeg" }))
          .then((bmp) => { if (cameraImage && cameraImage.close) cameraImage.close(); cameraImage = bmp; hudDirty = true; })
          .catch((e) => { stats.lastError = String(e); });
      }
    };
    sock.onclose = (ev) => {
      if (ws === sock) ws = null;
      stats.connected = false;
      // 1008: the server refused this page (another operator owns the session).
      if (ev && ev.code === 1008) { stats.refused = true; stats.lastError = ev.reason || "refused"; }
      // A refused handshake never opens; keep retrying slowly in case the server restarts.
      if (!opened) stats.refused = true;
      showStatus();
      setTimeout(connect, retryMs);
      retryMs = Math.min(retryMs * 2, 5000);
    };
  }

  function showStatus() {
    statusEl.textContent =
      (stats.connected ? "server: connected" : stats.refused ? "server: refused (" + (stats.lastError || "check the token URL") + ")" : "server: connecting...") +
      (stats.feedback && stats.feedback.message ? "\n" + stats.feedback.message : "") +
      "\nframes sent: " + stats.sent + (xrSession ? "\nXR session running" : "");
  }

  // ---------------------------------------------------------------- math
  function round(v, k) { return Math.round(v * k) / k; }
  // Column-major 4x4 rotation part to quaternion [x, y, z, w].
  function matToQuat(m, o) {
    const m00 = m[o], m10 = m[o + 1], m20 = m[o + 2];
    const m01 = m[o + 4], m11 = m[o + 5], m21 = m[o + 6];
    const m02 = m[o + 8], m12 = m[o + 9], m22 = m[o + 10];
    const tr = m00 + m11 + m22;
    let x, y, z, w, s;
    if (tr > 0) { s = Math.sqrt(tr + 1) * 2; w = 0.25 * s; x = (m21 - m12) / s; y = (m02 - m20) / s; z = (m10 - m01) / s; }
    else if (m00 > m11 && m00 > m22) { s = Math.sqrt(1 + m00 - m11 - m22) * 2; w = (m21 - m12) / s; x = 0.25 * s; y = (m01 + m10) / s; z = (m02 + m20) / s; }
    else if (m11 > m22) { s = Math.sqrt(1 + m11 - m00 - m22) * 2; w = (m02 - m20) / s; x = (m01 + m10) / s; y = 0.25 * s; z = (m12 + m21) / s; }
    else { s = Math.sqrt(1 + m22 - m00 - m11) * 2; w = (m10 - m01) / s; x = (m02 + m20) / s; y = (m12 + m21) / s; z = 0.25 * s; }
    const n = Math.hypot(x, y, z, w);
    return [x / n, y / n, z / n, w / n];
  }

  // ---------------------------------------------------------------- hand capture
  const poseBuf = new Float32Array(16 * N);
  const radiusBuf = new Float32Array(N);
  function handMessage(frame, hand, space) {
    const p = new Array(3 * N), q = new Array(4 * N), r = new Array(N), valid = new Array(N);
    const joints = JOINTS.map((name) => hand.get(name));
    let ok = false;
    try { ok = frame.fillPoses(joints, space, poseBuf); } catch (e) { ok = false; }
    if (ok) {
      try { frame.fillJointRadii(joints, radiusBuf); } catch (e) { radiusBuf.fill(0); }
      for (let i = 0; i < N; i++) {
        const o = 16 * i;
        p[3 * i] = round(poseBuf[o + 12], 1e6); p[3 * i + 1] = round(poseBuf[o + 13], 1e6); p[3 * i + 2] = round(poseBuf[o + 14], 1e6);
        const qq = matToQuat(poseBuf, o);
        for (let k = 0; k < 4; k++) q[4 * i + k] = round(qq[k], 1e6);
        r[i] = round(radiusBuf[i], 1e6); valid[i] = 1;
      }
      return { p, q, r, valid };
    }
    // Some joints missing: fall back to per-joint poses and mark the gaps invalid.
    let any = false;
    for (let i = 0; i < N; i++) {
      const jp = joints[i] ? frame.getJointPose(joints[i], space) : null;
      if (jp) {
        const t = jp.transform.position, o = jp.transform.orientation;
        p[3 * i] = round(t.x, 1e6); p[3 * i + 1] = round(t.y, 1e6); p[3 * i + 2] = round(t.z, 1e6);
        q[4 * i] = round(o.x, 1e6); q[4 * i + 1] = round(o.y, 1e6); q[4 * i + 2] = round(o.z, 1e6); q[4 * i + 3] = round(o.w, 1e6);
        r[i] = round(jp.radius || 0, 1e6); valid[i] = 1; any = true;
      } else {
        p[3 * i] = p[3 * i + 1] = p[3 * i + 2] = 0; q[4 * i] = q[4 * i + 1] = q[4 * i + 2] = 0; q[4 * i + 3] = 1;
        r[i] = 0; valid[i] = 0;
      }
    }
    return any ? { p, q, r, valid } : null;
  }

  // ---------------------------------------------------------------- XR session + HUD
  let xrSession = null, refSpace = null, gl = null, prog = null, tex = null, quad = null;
  let cameraImage = null, hudDirty = true, seq = 0;
  const hud = document.createElement("canvas");
  hud.width = 1024; hud.height = 896; // 4:3 camera area on top, force bars and status below
  const hudCtx = hud.getContext("2d");

  function drawHud() {
    const c = hudCtx, W = hud.width, camH = 768;
    c.fillStyle = "#000"; c.fillRect(0, 0, W, hud.height);
    if (cameraImage) c.drawImage(cameraImage, 0, 0, W, camH);
    else { c.fillStyle = "#888"; c.font = "40px sans-serif"; c.fillText("waiting for the robot camera...", 40, camH / 2); }
    const fb = stats.feedback;
    const fmax = fb && fb.force_max > 0 ? fb.force_max : 10;
    const sides = ["left", "right"];
    const barW = W / 12;
    for (let s = 0; s < 2; s++) {
      const f = fb && fb.forces ? fb.forces[sides[s]] || [] : [];
      for (let i = 0; i < 5; i++) {
        const x = (s * 6 + i + 0.6) * barW, v = Math.max(0, Math.min(1, (f[i] || 0) / fmax));
        c.fillStyle = "#333"; c.fillRect(x, camH + 10, barW * 0.7, 90);
        c.fillStyle = v < 0.6 ? "#3c3" : v < 0.85 ? "#ec3" : "#e33";
        c.fillRect(x, camH + 100 - 90 * v, barW * 0.7, 90 * v);
      }
    }
    c.fillStyle = fb && fb.recording ? "#e33" : "#aaa"; c.font = "34px sans-serif";
    c.fillText((fb && fb.recording ? "REC  episode " + fb.episode : "idle") + (fb && fb.message ? "  " + fb.message : ""), 20, 50);
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, hud);
    hudDirty = false;
  }

  function initGL() {
    const canvas = document.getElementById("gl");
    gl = canvas.getContext("webgl2", { xrCompatible: true, antialias: false });
    const vs = "#version 300 es\nin vec2 a;uniform mat4 mvp;out vec2 uv;void main(){uv=vec2(a.x*0.5+0.5,0.5-a.y*0.5);gl_Position=mvp*vec4(a,0.0,1.0);}";
    const fs = "#version 300 es\nprecision mediump float;in vec2 uv;uniform sampler2D t;out vec4 o;void main(){o=texture(t,uv);}";
    const sh = (type, src) => { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; };
    prog = gl.createProgram();
    gl.attachShader(prog, sh(gl.VERTEX_SHADER, vs)); gl.attachShader(prog, sh(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(prog);
    quad = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, quad);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1]), gl.STATIC_DRAW);
    tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }

  function mul(a, b) { // column-major 4x4
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0; for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k]; o[c * 4 + r] = s;
    }
    return o;
  }
  // Head-locked panel 1.2 m ahead, 0.8 m wide (egocentric robot view).
  const PANEL = new Float32Array([0.4, 0, 0, 0, 0, 0.35, 0, 0, 0, 0, 1, 0, 0, -0.1, -1.2, 1]);

  function onXRFrame(t, frame) {
    const session = frame.session;
    session.requestAnimationFrame(onXRFrame);
    stats.xrFrames++;
    const viewer = frame.getViewerPose(refSpace);
    if (viewer) {
      const hands = { left: null, right: null };
      for (const src of session.inputSources) {
        if (src.hand && (src.handedness === "left" || src.handedness === "right")) {
          hands[src.handedness] = handMessage(frame, src.hand, refSpace);
        }
      }
      const hp = viewer.transform.position, hq = viewer.transform.orientation;
      const msg = {
        v: PROTOCOL_VERSION, type: "frame", seq: seq++, t: t,
        head: { p: [hp.x, hp.y, hp.z], q: [hq.x, hq.y, hq.z, hq.w] },
        left: hands.left, right: hands.right,
      };
      if (ws && ws.readyState === WebSocket.OPEN && ws.bufferedAmount < MAX_BUFFERED) {
        ws.send(JSON.stringify(msg)); stats.sent++;
      } else stats.dropped++;
      // Render the HUD panel in each eye.
      const layer = session.renderState.baseLayer;
      gl.bindFramebuffer(gl.FRAMEBUFFER, layer.framebuffer);
      gl.clearColor(0.05, 0.05, 0.05, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      if (hudDirty) drawHud();
      gl.useProgram(prog);
      gl.bindBuffer(gl.ARRAY_BUFFER, quad);
      const loc = gl.getAttribLocation(prog, "a");
      gl.enableVertexAttribArray(loc); gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
      for (const view of viewer.views) {
        const vp = layer.getViewport(view);
        gl.viewport(vp.x, vp.y, vp.width, vp.height);
        // Head-locked: model = viewer transform * panel; view = inverse(eye transform).
        const model = mul(viewer.transform.matrix, PANEL);
        const mvp = mul(view.projectionMatrix, mul(view.transform.inverse.matrix, model));
        gl.uniformMatrix4fv(gl.getUniformLocation(prog, "mvp"), false, mvp);
        gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
      }
    }
    if (stats.xrFrames % 30 === 0) showStatus();
  }

  async function enterXR() {
    if (xrSession) return;
    try {
      const session = await navigator.xr.requestSession("immersive-vr", {
        requiredFeatures: ["local-floor"], optionalFeatures: ["hand-tracking"],
      });
      xrSession = session;
      if (!gl) initGL();
      await gl.makeXRCompatible();
      session.updateRenderState({ baseLayer: new XRWebGLLayer(session, gl) });
      refSpace = await session.requestReferenceSpace("local-floor");
      session.addEventListener("end", () => { xrSession = null; button.disabled = false; showStatus(); });
      session.requestAnimationFrame(onXRFrame);
      button.disabled = true;
      showStatus();
    } catch (e) {
      stats.lastError = String(e);
      statusEl.textContent = "could not start XR: " + e;
    }
  }

  // ---------------------------------------------------------------- why Enter VR is off
  // Shown next to the button: why no VR session can start here, and what to do instead.
  const helpEl = document.getElementById("xr-help");
  const REASONS = {
    "insecure": () => location.origin + " is not a secure origin, and browsers grant WebXR " +
      "only to pages served over HTTPS or from http://localhost.",
    "no-webxr": () => "this browser has no WebXR (navigator.xr is missing).",
    "no-immersive-vr": () => "this browser has WebXR but cannot start a VR session " +
      "(immersive-vr is not supported: no headset).",
  };
  function explainUnavailable(reason, detail) {
    stats.xrUnavailable = reason;
    // The plain-HTTP port to forward over USB: this page's, or the server's default.
    const port = location.protocol === "http:" ? location.port || "80" : "8080";
    const lines = [
      "Open this page in the Meta Quest browser on the headset.",
      "USB cable (plain HTTP): run adb reverse tcp:" + port + " tcp:" + port +
        " on this computer, then open http://localhost:" + port + "/" + location.search +
        " in the headset.",
      "Wi-Fi: open the https:// address that dexteleop-quest-serve printed (port 8443 by " +
        "default) and accept its certificate first (Advanced, then Proceed).",
      "Testing on a desktop: use a WebXR emulator, e.g. Meta's Immersive Web Emulator " +
        "browser extension or its runtime iwer, on http://localhost:" + port + "/" +
        location.search + ".",
    ];
    const why = document.createElement("p");
    const head = document.createElement("b");
    head.textContent = "Enter VR is unavailable: ";
    why.append(head, REASONS[reason]() + (detail ? " (" + detail + ")" : ""));
    const list = document.createElement("ul");
    for (const text of lines) {
      const li = document.createElement("li");
      li.textContent = text;
      list.append(li);
    }
    helpEl.replaceChildren(why, list);
    helpEl.dataset.reason = reason;
    helpEl.hidden = false;
    button.disabled = true;
    button.title = "Enter VR is unavailable: " + REASONS[reason]();
  }

  button.addEventListener("click", enterXR);
  if (!navigator.xr) {
    // Browsers hide navigator.xr on insecure origins, so that is the likelier cause.
    explainUnavailable(window.isSecureContext ? "no-webxr" : "insecure");
  } else {
    navigator.xr.isSessionSupported("immersive-vr").then(
      (ok) => {
        if (ok) { button.disabled = false; helpEl.hidden = true; button.title = ""; }
        else explainUnavailable("no-immersive-vr");
      },
      (e) => explainUnavailable("no-immersive-vr", String(e)),
    );
  }
  connect();
  showStatus();
})();
