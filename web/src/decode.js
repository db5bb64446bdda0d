// Decoding of window.SKELCAP_DATA (format "skelcap-viewer-data" version 1,
// docs/FORMATS.md): lengths are integers in units of `length_scale_m` metres
// (0.1 mm), flat per frame; this turns them into THREE.Vector3 / Float32Array.
import * as THREE from 'three';

export const FORMAT = 'skelcap-viewer-data';
export const VERSION = 1;

// Timeline classes of the poses.jsonl statuses (pipeline/track.h).
export const STATUS_COLOURS = {
  initialized: '#64b5f6',
  reinitialized: '#ffa726',
  limb_recovered: '#fff176',
  lost: '#ef5350',
};

// tracked -> no mark; initialized / reinitialized / limb_recovered marked;
// suspect, no_points and any frame without a pose are "lost".
export function statusClass(status, hasPose) {
  if (!hasPose || status === 'suspect' || status === 'no_points') return 'lost';
  if (status in STATUS_COLOURS) return status;
  return 'tracked';
}

function vectors(flat, offset, scale) {
  const out = [];
  for (let j = 0; j < 15; ++j) {
    const k = offset + 3 * j;
    out.push(new THREE.Vector3(flat[k] * scale, flat[k + 1] * scale, flat[k + 2] * scale));
  }
  return out;
}

function floats(ints, scale) {
  const out = new Float32Array(ints.length);
  for (let i = 0; i < ints.length; ++i) out[i] = ints[i] * scale;
  return out;
}

export function decodeData(raw) {
  if (raw.format !== FORMAT || raw.version !== VERSION) {
    throw new Error(`data.js: expected format ${FORMAT} version ${VERSION}, ` +
                    `got ${raw.format} version ${raw.version}`);
  }
  const s = raw.length_scale_m;
  const F = raw.frames.length;
  const nj = raw.joint_names.length * 3;
  const truthOf = raw.truth;
  const d = {
    title: raw.title,
    numFrames: F,
    frames: raw.frames,
    fps: raw.fps,
    status: raw.status,
    message: raw.message,
    hasPose: raw.has_pose,
    segments: raw.segments,
    cameras: raw.cameras,
    hasTruth: !!truthOf,
    hasHulls: !!raw.hulls,
    hasMedial: !!raw.medial,
    errorMm: raw.error_mm || null,
    notes: raw.notes || [],
    summaryLine: raw.summary_line || '',
    fitted: (i) => (raw.has_pose[i] ? vectors(raw.joints, i * nj, s) : null),
    truth: (i) => (truthOf && truthOf.has[i] ? vectors(truthOf.joints, i * nj, s) : null),
    hullInfo: (i) => {
      const h = raw.hulls && raw.hulls[i];
      return h ? { vertices: h.v.length / 3, triangles: h.t.length / 3 } : null;
    },
    hull: (i) => {
      const h = raw.hulls && raw.hulls[i];
      return h ? { positions: floats(h.v, s), triangles: new Uint32Array(h.t) } : null;
    },
    medial: (i) => {
      const m = raw.medial && raw.medial[i];
      return m ? floats(m, s) : null;
    },
    sceneCentre: () => {
      const c = new THREE.Vector3();
      let n = 0;
      for (let i = 0; i < F; ++i) {
        const src = raw.has_pose[i] ? raw.joints : (truthOf && truthOf.has[i] ? truthOf.joints : null);
        if (!src) continue;
        c.x += src[i * nj] * s;
        c.y += src[i * nj + 1] * s;
        c.z += src[i * nj + 2] * s;
        ++n;
      }
      return n ? c.divideScalar(n) : new THREE.Vector3(0, 0, 1);
    },
  };
  return d;
}
