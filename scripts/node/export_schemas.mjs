// Exports the official Foxglove JSON schemas from @foxglove/schemas into a folder, one file per
// schema name (e.g. foxglove.SceneUpdate.json), for scripts/validate_logs.py.
import { mkdir, writeFile } from "node:fs/promises";
import { createRequire } from "node:module";

// The package's jsonschema module is CommonJS.
const schemas = createRequire(import.meta.url)("@foxglove/schemas/jsonschema.js");

const out = process.argv[2] ?? "schemas";
await mkdir(out, { recursive: true });
let n = 0;
for (const [name, schema] of Object.entries(schemas)) {
  if (schema && typeof schema === "object" && typeof schema.title === "string") {
    await writeFile(`${out}/${schema.title}.json`, JSON.stringify(schema, null, 2) + "\n");
    n += 1;
  }
}
console.log(`exported ${n} Foxglove schemas to ${out}`);
