// compacta's browser viewer: the bed as one instanced sphere mesh, a record slider, a colouring choice,
// and the compaction curve and Z(rho) with the current record marked. The server (viewer/server.py)
// sends one record at a time as float32 blocks; window.compactaViewer exposes the state for tests.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { Lut } from 'three/addons/math/Lut.js';

const viewer = window.compactaViewer = {
  ready: false, error: null, instanceCount: 0, record: -1, step: -1, colour: 'force', cut: false,
  pores: false, poresShown: 0,
  statesLoaded: 0, frames: 0, trianglesDrawn: 0, curveMarker: null, curveDraws: 0, range: null,
};
const COLOURMAPS = { force: 'blackbody', overlap: 'cooltowarm', coordination: 'rainbow', order: 'cooltowarm',
                     height: 'cooltowarm', density: 'cooltowarm' };
// what each colouring shows and its unit (viewer/server.py's colour_values: render.py's quantities)
const LEGENDS = { force: ['force carried, sum of contact forces', 'N'], overlap: ['summed contact overlap / R', '1'],
                  coordination: ['non-zero contacts per particle', 'contacts'], order: ['local order q6', '1'],
                  height: ['height z', 'mm'], density: ['local density: sphere volume in its Laguerre cell / cell', '1'] };
const $ = (id) => document.getElementById(id);

function status(text) { $('status').textContent = text; }

function percentile(values, q) {
  const v = values.filter(Number.isFinite).sort((a, b) => a - b);
  if (!v.length) return NaN;
  return v[Math.min(v.length - 1, Math.floor(q * (v.length - 1)))];
}

function sphereImpostorMaterial() {
  return new THREE.ShaderMaterial({
    vertexShader: `
      varying vec3 vColour;
      varying vec3 vCentre;
      varying vec3 vPoint;
      varying float vRadius;
      void main() {
        vec4 centre = modelViewMatrix * instanceMatrix * vec4(0.0, 0.0, 0.0, 1.0);
        float radius = length((modelViewMatrix * instanceMatrix * vec4(1.0, 0.0, 0.0, 0.0)).xyz);
        // the square must cover the silhouette, which perspective widens: scale by distance / tangent length
        float d = length(centre.xyz);
        float grow = d / sqrt(max(d * d - radius * radius, 1e-6 * d * d));
        vec3 point = centre.xyz + vec3(position.xy * radius * grow, 0.0);
        vColour = instanceColor;
        vCentre = centre.xyz;
        vRadius = radius;
        vPoint = point;
        gl_Position = projectionMatrix * vec4(point, 1.0);
      }`,
    fragmentShader: `
      uniform mat4 projectionMatrix;
      varying vec3 vColour;
      varying vec3 vCentre;
      varying vec3 vPoint;
      varying float vRadius;
      void main() {
        // ray from the camera (the view-space origin) through this fragment, against the sphere
        vec3 ray = normalize(vPoint);
        float b = dot(ray, vCentre);
        float h = b * b - dot(vCentre, vCentre) + vRadius * vRadius;
        if (h < 0.0) discard;
        vec3 hit = ray * (b - sqrt(h));
        vec3 normal = (hit - vCentre) / vRadius;
        vec4 clip = projectionMatrix * vec4(hit, 1.0);
        gl_FragDepth = 0.5 * (clip.z / clip.w) + 0.5;
        vec3 light = normalize(vec3(-0.45, 0.55, 0.7));
        float diffuse = max(dot(normal, light), 0.0);
        float specular = pow(max(dot(normal, normalize(light + vec3(0.0, 0.0, 1.0))), 0.0), 40.0);
        gl_FragColor = vec4(vColour * (0.28 + 0.72 * diffuse) + 0.35 * specular, 1.0);
      }`,
  });
}

class BedView {
  constructor(summary) {
    this.summary = summary;
    this.R = summary.radius;                       // the scene works in units of R
    const n = summary.n;
    const host = $('view');
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    this.renderer.setSize(host.clientWidth, host.clientHeight);
    host.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xffffff);
    // Each sphere is one camera-facing square (2 triangles) whose fragments are ray-cast against the
    // sphere: exact silhouettes and depths at any zoom, so 40k spheres cost 80k triangles.
    this.mesh = new THREE.InstancedMesh(new THREE.PlaneGeometry(2, 2), sphereImpostorMaterial(), n);
    this.mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.mesh.setColorAt(0, new THREE.Color());       // creates instanceColor
    this.mesh.frustumCulled = false;
    this.scene.add(this.mesh);
    this.walls = this.makeWalls();
    const rd = summary.die_radius / this.R || 10;
    const h = (summary.upper_z[0] - summary.lower_z[0]) / this.R;
    this.camera = new THREE.PerspectiveCamera(35, host.clientWidth / host.clientHeight, 0.1, 1e4);
    this.camera.up.set(0, 0, 1);
    // from the +y side, as render.py looks: the cut hides y > 0, so its face (y = 0) faces this camera
    this.camera.position.set(0, 3.2 * Math.max(rd, h), 0.6 * h + 0.8 * rd);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0, 0.35 * h);
    this.controls.update();
    this.lut = new Lut('blackbody', 256);
    window.addEventListener('resize', () => {
      this.renderer.setSize(host.clientWidth, host.clientHeight);
      this.camera.aspect = host.clientWidth / host.clientHeight;
      this.camera.updateProjectionMatrix();
      this.requestRender();
    });
    // draw on demand (camera moved, data or colours changed), not every frame: an idle page costs nothing
    this.controls.addEventListener('change', () => this.requestRender());
    this.pending = false;
    // milliseconds per frame over n frames drawn while the bed turns; reading one pixel back after each
    // frame waits until it is drawn (gl.finish does not in Chromium, whose GPU process runs asynchronously)
    viewer.benchmarkFrames = (frames) => {
      const gl = this.renderer.getContext();
      const pixel = new Uint8Array(4);
      const t0 = performance.now();
      for (let k = 0; k < frames; k++) {
        this.scene.rotation.z += 2 * Math.PI / frames;
        this.renderer.render(this.scene, this.camera);
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      }
      this.scene.rotation.z = 0;
      this.requestRender();
      return (performance.now() - t0) / frames;
    };
  }

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.renderer.render(this.scene, this.camera);
      viewer.frames += 1;
      viewer.trianglesDrawn = this.renderer.info.render.triangles;
    });
  }

  makeWalls() {
    const rd = this.summary.die_radius / this.R;
    const group = new THREE.Group();
    if (rd > 0) {
      const material = new THREE.MeshBasicMaterial({ color: 0x7788aa, wireframe: true, transparent: true, opacity: 0.25 });
      const die = new THREE.Mesh(new THREE.CylinderGeometry(rd, rd, 1, 48, 1, true), material);
      die.rotation.x = Math.PI / 2;               // three's cylinder axis is y; the die axis is z
      const disc = new THREE.CircleGeometry(rd, 48);
      const punchMaterial = new THREE.MeshBasicMaterial({ color: 0x7788aa, transparent: true, opacity: 0.15,
                                                          side: THREE.DoubleSide, depthWrite: false });
      this.lower = new THREE.Mesh(disc, punchMaterial);
      this.upper = new THREE.Mesh(disc, punchMaterial);
      this.die = die;
      group.add(die, this.lower, this.upper);
    }
    this.scene.add(group);
    return group;
  }

  show(record, data) {
    this.record = record;
    const n = this.summary.n;
    const fields = this.summary.state_fields;
    const block = (name) => data.subarray(fields.indexOf(name) * n, (fields.indexOf(name) + 1) * n);
    this.data = { x: block('x'), y: block('y'), z: block('z'), radius: block('radius') };
    for (const c of this.summary.colourings) this.data[c] = block(c);
    if (this.die) {
      const lo = this.summary.lower_z[record] / this.R, hi = this.summary.upper_z[record] / this.R;
      this.die.scale.set(1, hi - lo, 1);
      this.die.position.set(0, 0, 0.5 * (lo + hi));
      this.lower.position.set(0, 0, lo);
      this.upper.position.set(0, 0, hi);
    }
    this.layout();
  }

  layout() {
    // instance k draws the k-th shown particle: with the cut only y <= 0, so count = shown particles
    const started = performance.now();
    const { x, y, z, radius } = this.data;
    const values = this.data[viewer.colour];
    const n = this.summary.n;
    const lo = viewer.colour === 'force' ? 0 : percentile(Array.from(values), 0);
    let hi = viewer.colour === 'force' ? percentile(Array.from(values), 0.99) : percentile(Array.from(values), 1);
    if (!(hi > lo)) hi = lo + 1;
    this.lut.setColorMap(COLOURMAPS[viewer.colour], 256);
    this.lut.setMin(lo);
    this.lut.setMax(hi);
    const m = new THREE.Matrix4();
    const colour = new THREE.Color();
    const grey = new THREE.Color(0x999999);
    let shown = 0;
    for (let i = 0; i < n; i++) {
      if (viewer.cut && y[i] > 0) continue;
      const r = radius[i] / this.R;
      m.makeScale(r, r, r);
      m.setPosition(x[i] / this.R, y[i] / this.R, z[i] / this.R);
      this.mesh.setMatrixAt(shown, m);
      const v = values[i];
      this.mesh.setColorAt(shown, Number.isFinite(v) ? colour.copy(this.lut.getColor(Math.min(Math.max(v, lo), hi))) : grey);
      shown += 1;
    }
    this.mesh.count = shown;
    this.mesh.instanceMatrix.needsUpdate = true;
    this.mesh.instanceColor.needsUpdate = true;
    viewer.instanceCount = this.mesh.count;
    viewer.range = [lo, hi];
    viewer.poresShown = this.layoutPores(m);
    viewer.statusText = `${shown} of ${n} spheres shown` + (viewer.cut ? ' (cut: y > 0 hidden)' : '')
      + (viewer.pores && viewer.cut ? `, ${viewer.poresShown} pores in the cut face` : '')
      + `; sigma_up = ${this.summary.curves.sigma_upper[this.record].toPrecision(4)} Pa`;
    status(viewer.statusText);
    viewer.layoutMs = performance.now() - started;
    this.drawLegend(lo, hi);
    this.requestRender();
  }

  // The open pores of a record (viewer/server.py's pores: the largest sphere about each orthocentre of the
  // weighted Delaunay tetrahedra that overlaps none of its four particles), drawn translucent.
  showPores(record, data) {
    const m = data.length / 4;
    this.pores = { record, x: data.subarray(0, m), y: data.subarray(m, 2 * m), z: data.subarray(2 * m, 3 * m),
                   r: data.subarray(3 * m, 4 * m) };
    if (this.poreMesh) {
      this.scene.remove(this.poreMesh);
      this.poreMesh.geometry.dispose();
      this.poreMesh.material.dispose();
    }
    const material = new THREE.MeshBasicMaterial({ color: 0x2a7fff, transparent: true, opacity: 0.35, depthWrite: false });
    this.poreMesh = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 12, 8), material, Math.max(m, 1));
    this.poreMesh.frustumCulled = false;
    this.scene.add(this.poreMesh);
    this.layout();
  }

  // Only with the cut, and only the pores of the cut face's slab one mean radius deep (-R < y <= 0): the
  // pores behind it would hide each other.
  layoutPores(m) {
    if (!this.poreMesh) return 0;
    let count = 0;
    if (viewer.pores && viewer.cut && this.pores.record === this.record) {
      const { x, y, z, r } = this.pores;
      for (let i = 0; i < x.length; i++) {
        if (y[i] > 0 || y[i] <= -this.R) continue;
        const s = r[i] / this.R;
        m.makeScale(s, s, s);
        m.setPosition(x[i] / this.R, y[i] / this.R, z[i] / this.R);
        this.poreMesh.setMatrixAt(count, m);
        count += 1;
      }
    }
    this.poreMesh.count = count;
    this.poreMesh.instanceMatrix.needsUpdate = true;
    return count;
  }

  drawLegend(lo, hi) {
    const canvas = $('legend');
    canvas.width = canvas.clientWidth;
    canvas.height = canvas.clientHeight;
    const ctx = canvas.getContext('2d');
    for (let px = 0; px < canvas.width; px++) {
      ctx.fillStyle = '#' + this.lut.getColor(lo + (hi - lo) * px / (canvas.width - 1)).getHexString();
      ctx.fillRect(px, 0, 1, canvas.height);
    }
    const [what, unit] = LEGENDS[viewer.colour];
    $('legend-title').textContent = `${what} [${unit}]`;
    $('legend-min').textContent = `${lo.toPrecision(3)} ${unit}`;
    $('legend-max').textContent = `${hi.toPrecision(3)} ${unit}`;
  }
}

class Curve {
  // y(rho) on a plain canvas, the current record marked
  constructor(canvas, summary, key, label, few = null) {
    this.canvas = canvas;
    this.rho = summary.curves.density;
    this.y = summary.curves[key];
    this.label = label;
    this.few = few;          // per record: true where the value rests on too few particles (drawn hollow, grey)
  }

  draw(record) {
    const c = this.canvas;
    c.width = c.clientWidth;
    c.height = c.clientHeight;
    const ctx = c.getContext('2d');
    const pad = { l: 52, r: 10, t: 18, b: 30 };
    const pts = this.rho.map((r, k) => [r, this.y[k]]).filter(([, v]) => v !== null && Number.isFinite(v));
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, c.width, c.height);
    ctx.fillStyle = '#000';
    ctx.font = '12px sans-serif';
    ctx.fillText(this.label, pad.l, 12);
    if (!pts.length) return null;
    const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
    const x0 = Math.min(...xs), x1 = Math.max(...xs) > x0 ? Math.max(...xs) : x0 + 1;
    const y0 = Math.min(0, ...ys), y1 = Math.max(...ys) > y0 ? Math.max(...ys) : y0 + 1;
    const X = (v) => pad.l + (v - x0) / (x1 - x0) * (c.width - pad.l - pad.r);
    const Y = (v) => c.height - pad.b - (v - y0) / (y1 - y0) * (c.height - pad.t - pad.b);
    ctx.strokeStyle = '#888';
    ctx.strokeRect(pad.l, pad.t, c.width - pad.l - pad.r, c.height - pad.t - pad.b);
    ctx.fillText(x0.toFixed(3), pad.l - 10, c.height - 12);
    ctx.fillText(x1.toFixed(3), c.width - pad.r - 34, c.height - 12);
    ctx.fillText('rho', (c.width + pad.l) / 2 - 8, c.height - 4);
    ctx.fillText(y1.toPrecision(3), 2, pad.t + 10);
    ctx.fillText(y0.toPrecision(3), 2, c.height - pad.b);
    ctx.strokeStyle = '#1f5fa8';
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    pts.forEach(([r, v], k) => (k ? ctx.lineTo(X(r), Y(v)) : ctx.moveTo(X(r), Y(v))));
    ctx.stroke();
    if (this.few) {
      ctx.strokeStyle = '#999';
      ctx.lineWidth = 1;
      this.rho.forEach((r, k) => {
        const v = this.y[k];
        if (!this.few[k] || v === null || !Number.isFinite(v)) return;
        ctx.beginPath();
        ctx.arc(X(r), Y(v), 3, 0, 2 * Math.PI);
        ctx.stroke();
      });
    }
    const v = this.y[record];
    if (v === null || !Number.isFinite(v)) return { record, rho: this.rho[record], value: null };
    ctx.fillStyle = '#d62728';
    ctx.beginPath();
    ctx.arc(X(this.rho[record]), Y(v), 5, 0, 2 * Math.PI);
    ctx.fill();
    return { record, rho: this.rho[record], value: v, x: X(this.rho[record]), y: Y(v) };
  }
}

async function main() {
  const response = await fetch('/api/summary');
  if (!response.ok) throw new Error(`summary: HTTP ${response.status}`);
  const summary = await response.json();
  viewer.summary = summary;
  $('title').innerHTML = `<b>${summary.path}</b>: N = ${summary.n}, ${summary.records} records`;
  const bed = new BedView(summary);
  const curves = [new Curve($('curve-sigma'), summary, 'sigma_upper', 'sigma_up [Pa] against rho'),
                  new Curve($('curve-z'), summary, 'Z', `bulk mean coordination Z against rho (o: < ${summary.min_bulk} `
                            + 'bulk particles)', summary.curves.n_bulk.map((n) => n < summary.min_bulk))];
  viewer.fewBulkStates = summary.curves.n_bulk.filter((n) => n < summary.min_bulk).length;
  const slider = $('record');
  slider.max = String(summary.records - 1);
  slider.value = String(summary.records - 1);
  let wanted = null, loading = false;

  async function load() {
    if (loading || wanted === null) return;
    loading = true;
    const record = wanted;
    wanted = null;
    try {
      const r = await fetch(`/api/state?record=${record}`);
      if (!r.ok) throw new Error(`state ${record}: HTTP ${r.status}`);
      const data = new Float32Array(await r.arrayBuffer());
      bed.show(record, data);
      if (viewer.pores) {
        const p = await fetch(`/api/pores?record=${record}`);
        if (!p.ok) throw new Error(`pores ${record}: HTTP ${p.status}`);
        bed.showPores(record, new Float32Array(await p.arrayBuffer()));
      }
      viewer.record = record;
      viewer.step = summary.steps[record];
      viewer.statesLoaded += 1;
      const markers = curves.map((c) => c.draw(record));
      viewer.curveMarker = markers[0];
      viewer.zMarker = markers[1];
      viewer.curveDraws += 1;
      $('record-label').textContent = `${record} (step ${viewer.step}, rho = ${summary.curves.density[record].toFixed(4)})`;
    } catch (err) {
      viewer.error = String(err);
      status(viewer.error);
    } finally {
      loading = false;
      if (wanted !== null) load(); else viewer.ready = true;
    }
  }
  function request(record) { wanted = record; viewer.ready = false; load(); }

  slider.addEventListener('input', () => request(Number(slider.value)));
  $('colour').addEventListener('change', () => { viewer.colour = $('colour').value; bed.layout(); });
  $('cut').addEventListener('change', () => { viewer.cut = $('cut').checked; bed.layout(); });
  $('pores').addEventListener('change', () => {
    viewer.pores = $('pores').checked;
    if (viewer.pores && (!bed.pores || bed.pores.record !== viewer.record)) request(viewer.record); else bed.layout();
  });
  request(summary.records - 1);
}

main().catch((err) => { viewer.error = String(err); status(viewer.error); });
