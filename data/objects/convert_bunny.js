// Converts the npm package `bunny` (public domain, Mikola Lysenko's copy of the
// Stanford bunny) into data/objects/bunny.ply. Run from a directory where
// `npm pack bunny && tar xzf bunny-*.tgz` has been done:
//   node convert_bunny.js package/index.js > bunny.ply
// Transform: the package is y-up; we rotate to z-up, (x, y, z) -> (x, -z, y)
// (a proper rotation), centre the axis-aligned bounding box at the origin and
// scale uniformly so that the largest bounding-box extent is 0.100 m.
const b = require(require("path").resolve(process.argv[2] || "package/index.js"));
const P = b.positions.map(p => [p[0], -p[2], p[1]]);
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (const p of P) for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], p[i]); hi[i] = Math.max(hi[i], p[i]); }
const ext = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
const s = 0.1 / ext;
const c = [0, 1, 2].map(i => 0.5 * (lo[i] + hi[i]));
const out = [];
out.push("ply", "format ascii 1.0",
  "comment Stanford bunny (Stanford 3D Scanning Repository) via npm package bunny 1.0.1, public domain",
  "comment metres, z up, bounding box centred at the origin, largest extent 0.100 m; see LICENSE-bunny.md",
  `element vertex ${P.length}`, "property float x", "property float y", "property float z",
  `element face ${b.cells.length}`, "property list uchar int vertex_indices", "end_header");
for (const p of P) out.push([0, 1, 2].map(i => ((p[i] - c[i]) * s).toPrecision(8)).join(" "));
for (const f of b.cells) out.push(`3 ${f[0]} ${f[1]} ${f[2]}`);
process.stdout.write(out.join("\n") + "\n");
