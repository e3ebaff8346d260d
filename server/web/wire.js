// Decoder of the gateway's binary WebSocket messages; the layout is specified
// in server/ws_frame.h (keep both in step). Arrays are views on the received
// ArrayBuffer (every section is 4-byte aligned), so a frame costs no copy.

export const STAMPS = ['trigger', 'capture', 'assembled', 'recon_start', 'recon_end', 'published',
                       'gateway_received', 'gateway_sent'];
export const FLAG_DRACO = 1, FLAG_COLORS = 2, FLAG_PARTIAL = 4;

function magicOf(view) {
  return String.fromCharCode(view.getUint8(0), view.getUint8(1), view.getUint8(2), view.getUint8(3));
}

function header(buffer) {
  if (buffer.byteLength < 32) throw new Error('short message');
  const v = new DataView(buffer);
  const h = {
    magic: magicOf(v),
    version: v.getUint16(4, true),
    flags: v.getUint16(6, true),
    frameId: Number(v.getBigUint64(8, true)),
    countA: v.getUint32(16, true),
    countB: v.getUint32(20, true),
    payloadBytes: v.getUint32(24, true),
    stampCount: v.getUint32(28, true),
    stamps: {},
  };
  if (h.version !== 1) throw new Error('unsupported version ' + h.version);
  h.payloadOffset = 32 + 8 * h.stampCount;
  if (buffer.byteLength !== h.payloadOffset + h.payloadBytes) throw new Error('size mismatch');
  for (let i = 0; i < Math.min(h.stampCount, STAMPS.length); ++i) {
    // ns since the Unix epoch → ms (double: ~0.25 µs resolution, plenty here)
    h.stamps[STAMPS[i]] = Number(v.getBigInt64(32 + 8 * i, true)) / 1e6;
  }
  return h;
}

// {kind:'mesh', frameId, flags, vertexCount, faceCount, stamps, positions, indices, colors, draco}
// or {kind:'track', frameId, vertexCount, stamps, vertexSegments, segmentIds, reliabilities}.
export function decode(buffer) {
  const h = header(buffer);
  const o = h.payloadOffset;
  if (h.magic === 'HCMF') {
    const m = { kind: 'mesh', frameId: h.frameId, flags: h.flags, vertexCount: h.countA, faceCount: h.countB,
                stamps: h.stamps, partial: (h.flags & FLAG_PARTIAL) !== 0 };
    if (h.flags & FLAG_DRACO) {
      m.draco = buffer.slice(o, o + h.payloadBytes);
      return m;
    }
    const V = h.countA, F = h.countB;
    m.positions = new Float32Array(buffer, o, 3 * V);
    m.indices = new Uint32Array(buffer, o + 12 * V, 3 * F);
    m.colors = (h.flags & FLAG_COLORS) ? new Uint8Array(buffer, o + 12 * V + 12 * F, 3 * V) : null;
    return m;
  }
  if (h.magic === 'HCTF') {
    const S = h.countB;
    const n = (h.payloadBytes - 8 * S) / 4;
    const t = { kind: 'track', frameId: h.frameId, vertexCount: h.countA, stamps: h.stamps,
                vertexSegments: new Uint32Array(buffer, o, n), segmentIds: [], reliabilities: [] };
    const v = new DataView(buffer, o + 4 * n, 8 * S);
    for (let i = 0; i < S; ++i) {
      t.segmentIds.push(v.getUint32(8 * i, true));
      t.reliabilities.push(v.getFloat32(8 * i + 4, true));
    }
    return t;
  }
  throw new Error('unknown magic ' + h.magic);
}

// Wall-clock now in ms since the epoch with sub-ms resolution.
export function nowMs() {
  return performance.timeOrigin + performance.now();
}
