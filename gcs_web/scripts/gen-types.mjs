// Generate src/generated/contracts.ts from the JSON Schema on stdin
// (scripts/dump_schema.py). With --check, exit 1 when the committed file differs.
import { readFileSync, writeFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { compile } from "json-schema-to-typescript";

const target = fileURLToPath(new URL("../src/generated/contracts.ts", import.meta.url));
const schema = JSON.parse(readFileSync(0, "utf8"));
const banner = "/* Generated from skydrop_contracts by `npm run gen:types` (scripts/dump_schema.py). Do not edit. */";
const ts = await compile(schema, "SkydropContracts", {
  bannerComment: banner,
  additionalProperties: false,
  strictIndexSignatures: true,
  style: { singleQuote: false, printWidth: 110 },
});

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
