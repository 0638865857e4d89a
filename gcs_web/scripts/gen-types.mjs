// Generate src/generated/contracts.ts from the JSON Schema on stdin
// (scripts/dump_schema.py). With --check, exit 1 when the committed file differs.
import { readFileSync, writeFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { compile } from "json-schema-to-typescript";

const target = fileURLToPath(new URL("../src/generated/contracts.ts", import.meta.url));
const schema = JSON.parse(readFileSync(0, "utf8"));
const banner = "/* Generated from skydrop_contracts by `npm run gen:types` (scripts/dump_schema.py). Do not edit. */";
const types = await compile(schema, "SkydropContracts", {
  bannerComment: banner,
  additionalProperties: false,
  strictIndexSignatures: true,
  style: { singleQuote: false, printWidth: 110 },
});
const ts = types + valueLists(schema.$defs);

/** Each string enumeration of `defs` also as a runtime list of its values (`<Name>Values`), in
 * declaration order, for what a type cannot do: options of a select, a membership test. */
function valueLists(defs) {
  const lists = [];
  for (const [key, def] of Object.entries(defs)) {
    if (def.type !== "string" || !Array.isArray(def.enum)) continue;
    const name = def.title ?? key;
    if (!types.includes(`export type ${name} =`)) throw new Error(`no type ${name} generated for $defs.${key}`);
    const head = `export const ${name}Values: readonly ${name}[] = [`;
    const line = `${head}${def.enum.map((v) => JSON.stringify(v)).join(", ")}];`;
    lists.push(line.length <= 110 ? line : `${head}\n${def.enum.map((v) => `  ${JSON.stringify(v)},\n`).join("")}];`);
  }
  return lists.length ? `\n${lists.join("\n")}\n` : "";
}

if (process.argv.includes("--check")) {
  let current = "";
  try {
    current = readFileSync(target, "utf8");
  } catch {
    // missing counts as out of date
  }
  if (current !== ts) {
    console.error(`${target} is out of date: run \`npm run gen:types\` in gcs_web/`);
    process.exit(1);
  }
  console.log("generated types are up to date");
} else {
  writeFileSync(target, ts);
  console.log(`wrote ${target}`);
}
