// sketch2pose's 3-D view of assembly.glb: WebGL 2, no library, no network.
// The GLB is embedded in the page (base64); each part node's extras.step says which step placed
// it (-1: given), and the slider shows the assembly as it stood after a step. Drag to orbit, wheel to zoom,
// double-click to frame it again. Triangles are shaded flat from screen-space derivatives
// (glTF meshes without normals are drawn flat, as CAD parts look).
"use strict";

const mat4 = {
  mul(a, b) { // column-major a * b
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
    return o;
  },
  perspective(fovy, aspect, near, far) {
    const f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
    o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1; o[14] = 2 * far * near / (near - far);
    return o;
  },
  lookAt(eye, at, up) {
    const sub = (a, b) => a.map((x, i) => x - b[i]);
    const norm = (v) => { const l = Math.hypot(...v); return v.map((x) => x / l); };
    const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x);
    return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0, -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
  },
  point(m, p) {
    return [0, 1, 2].map((r) => m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r]);
  },
};

function parseGlb(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (view.getUint32(0, true) !== 0x46546c67) throw new Error("not a GLB file");
  const jsonLength = view.getUint32(12, true);
  const gltf = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
  const binStart = 20 + jsonLength + 8;
  return { gltf, bin: bytes.subarray(binStart, binStart + view.getUint32(20 + jsonLength, true)) };
}

function accessorData(gltf, bin, index) {
  const a = gltf.accessors[index], v = gltf.bufferViews[a.bufferView];
  const n = a.count * (a.type === "VEC3" ? 3 : 1), start = bin.byteOffset + v.byteOffset + (a.byteOffset || 0);
  const copy = bin.buffer.slice(start, start + n * 4);
  return a.componentType === 5126 ? new Float32Array(copy) : new Uint32Array(copy);
}

const VERTEX = `#version 300 es
uniform mat4 u_model, u_viewProj;
in vec3 a_position;
out vec3 v_world;
void main() { vec4 w = u_model * vec4(a_position, 1.0); v_world = w.xyz; gl_Position = u_viewProj * w; }`;
const FRAGMENT = `#version 300 es
precision highp float;
uniform vec3 u_color, u_light;
in vec3 v_world;
out vec4 color;
void main() {
  vec3 n = normalize(cross(dFdx(v_world), dFdy(v_world)));
  float lit = 0.35 + 0.65 * abs(dot(n, u_light));
  color = vec4(u_color * lit, 1.0);
}`;

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}

function startViewer(canvas, slider, label, glbBase64, stepNames) {
  const gl = canvas.getContext("webgl2", { antialias: true, preserveDrawingBuffer: true });
  if (!gl) { label.textContent = "this browser has no WebGL 2: open assembly.glb in any glTF viewer"; return; }
  const program = gl.createProgram();
  gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX));
  gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
  gl.linkProgram(program);
  const loc = (n) => gl.getUniformLocation(program, n);
  const bytes = Uint8Array.from(atob(glbBase64), (c) => c.charCodeAt(0));
  const { gltf, bin } = parseGlb(bytes);
  const root = gltf.nodes[0], parts = [];
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const child of root.children) {
    const node = gltf.nodes[child], prim = gltf.meshes[node.mesh].primitives[0];
    const model = mat4.mul(new Float32Array(root.matrix), new Float32Array(node.matrix));
    const positions = accessorData(gltf, bin, prim.attributes.POSITION), indices = accessorData(gltf, bin, prim.indices);
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ARRAY_BUFFER, positions, gl.STATIC_DRAW);
    const at = gl.getAttribLocation(program, "a_position");
    gl.enableVertexAttribArray(at);
    gl.vertexAttribPointer(at, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices, gl.STATIC_DRAW);
    const acc = gltf.accessors[prim.attributes.POSITION];
    for (const x of [0, 1]) for (const y of [0, 1]) for (const z of [0, 1]) {
      const p = mat4.point(model, [[acc.min, acc.max][x][0], [acc.min, acc.max][y][1], [acc.min, acc.max][z][2]]);
      for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], p[i]); hi[i] = Math.max(hi[i], p[i]); }
    }
    const colour = gltf.materials[prim.material].pbrMetallicRoughness.baseColorFactor.slice(0, 3);
    const step = (node.extras || {}).step;
    parts.push({ name: node.name, step: Number.isInteger(step) ? step : -1, vao, count: indices.length, model, colour });
  }
  const centre = lo.map((x, i) => (x + hi[i]) / 2), radius = Math.max(1e-6, Math.hypot(...hi.map((x, i) => x - lo[i])) / 2);
  const last = Math.max(-1, ...parts.map((p) => p.step));
  slider.min = "-1";
  slider.max = String(last);
  slider.value = String(last);
  const view = { yaw: 0.8, pitch: 0.5, distance: 3.2 };
  function draw() {
    const shown = Number(slider.value);
    label.textContent = stepNames[shown] || `step ${shown}`;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    gl.viewport(0, 0, w, h);
    gl.clearColor(0.97, 0.97, 0.98, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.useProgram(program);
    const d = view.distance * radius;
    const eye = [centre[0] + d * Math.cos(view.pitch) * Math.sin(view.yaw), centre[1] + d * Math.sin(view.pitch),
      centre[2] + d * Math.cos(view.pitch) * Math.cos(view.yaw)];
    const viewProj = mat4.mul(mat4.perspective(0.6, w / Math.max(1, h), d / 100, d * 10), mat4.lookAt(eye, centre, [0, 1, 0]));
    gl.uniformMatrix4fv(loc("u_viewProj"), false, viewProj);
    const light = eye.map((x, i) => x - centre[i]), l = Math.hypot(...light);
    gl.uniform3fv(loc("u_light"), light.map((x) => x / l));
    for (const p of parts) {
      if (p.step > shown) continue;
      gl.uniformMatrix4fv(loc("u_model"), false, p.model);
      gl.uniform3fv(loc("u_color"), p.step === shown && shown >= 0 ? [0.85, 0.15, 0.1] : p.colour);
      gl.bindVertexArray(p.vao);
      gl.drawElements(gl.TRIANGLES, p.count, gl.UNSIGNED_INT, 0);
    }
  }
  let dragging = null;
  canvas.addEventListener("pointerdown", (e) => { dragging = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", () => { dragging = null; });
  canvas.addEventListener("pointermove", (e) => {
    if (!dragging) return;
    view.yaw -= (e.clientX - dragging[0]) * 0.01;
    view.pitch = Math.max(-1.5, Math.min(1.5, view.pitch + (e.clientY - dragging[1]) * 0.01));
    dragging = [e.clientX, e.clientY];
    requestAnimationFrame(draw);
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    view.distance = Math.max(1.2, Math.min(20, view.distance * Math.exp(e.deltaY * 0.001)));
    requestAnimationFrame(draw);
  }, { passive: false });
  canvas.addEventListener("dblclick", () => { Object.assign(view, { yaw: 0.8, pitch: 0.5, distance: 3.2 }); requestAnimationFrame(draw); });
  slider.addEventListener("input", () => requestAnimationFrame(draw));
  window.addEventListener("resize", () => requestAnimationFrame(draw));
  draw();
  canvas.dataset.ready = "1";
}
