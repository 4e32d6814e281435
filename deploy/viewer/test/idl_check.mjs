// Checks that every idl/*.idl file of the repository, preprocessed as the MCAP recorder does
// (common.idl first, preprocessor lines removed), parses with @foxglove/omgidl-parser, and that
// a MessageReader can be built for each of its structs. Exit code 1 on any failure.
import fs from "node:fs";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";
import { IDL_DIR, schemaText } from "./idl.mjs";

let failures = 0;
for (const file of fs.readdirSync(IDL_DIR).filter((f) => f.endsWith(".idl")).sort()) {
  let defs;
  try {
    defs = parseIDL(schemaText(file));
  } catch (e) {
    failures++;
    console.log(`FAIL ${file}: ${e.message}`);
    continue;
  }
  const structs = defs.filter((d) => d.aggregatedKind === "struct").map((d) => d.name);
  for (const name of structs) {
    try {
      new MessageReader(name, defs);
      new MessageWriter(name, defs, { kind: 1 });
    } catch (e) {
      failures++;
      console.log(`FAIL ${file}: ${name}: ${e.message}`);
    }
  }
  console.log(`ok   ${file}: ${structs.length} structs (${structs.join(", ")})`);
}
console.log(failures ? `${failures} failure(s)` : "every IDL file parses");
process.exit(failures ? 1 : 0);
