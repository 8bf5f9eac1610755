// Wavefront OBJ control meshes, read the way the server reads them (engine/io/obj.h): only `v`
// and `f` lines count, corners `a`, `a/b`, `a//c`, `a/b/c` use `a`, 1-based or negative
// indices, 3 or 4 corners. The page parses the upload itself to preview it and find its
// boundary loops; the job still sends the OBJ text, so the server's line-numbered errors apply.

export class ObjError extends Error {
  constructor(line, message) {
    super(`line ${line}: ${message}`);
    this.line = line;
  }
}

/** @returns {{vertices: number[][], faces: number[][]}} 0-based faces */
export function parseObj(text) {
  const vertices = [];
  const faces = [];
  const lines = text.split(/\r?\n/);
  lines.forEach((raw, i) => {
    const line = raw.replace(/#.*/, '').trim();
    if (!line) return;
    const [keyword, ...rest] = line.split(/\s+/);
    if (keyword === 'v') {
      if (rest.length < 3) throw new ObjError(i + 1, 'a vertex needs 3 coordinates');
      const xyz = rest.slice(0, 3).map(Number);
      if (xyz.some((c, k) => Number.isNaN(c) && !/^[+-]?(nan|inf(inity)?)$/i.test(rest[k]))) {
        throw new ObjError(i + 1, `'${rest.slice(0, 3).join(' ')}' are not numbers`);
      }
      vertices.push(xyz);
    } else if (keyword === 'f') {
      if (rest.length !== 3 && rest.length !== 4) throw new ObjError(i + 1, `a face has 3 or 4 corners, not ${rest.length}`);
      faces.push(rest.map((corner) => {
        const n = Number.parseInt(corner.split('/')[0], 10);
        if (!Number.isInteger(n) || n === 0) throw new ObjError(i + 1, `'${corner}' is not a vertex index`);
        const index = n > 0 ? n - 1 : vertices.length + n;
        if (index < 0 || index >= vertices.length) throw new ObjError(i + 1, `vertex ${n} does not exist (yet)`);
        return index;
      }));
    }
  });
  if (!faces.length) throw new ObjError(lines.length, 'the file has no faces');
  return { vertices, faces };
}

