// The IDL text of a foothold topic type as the MCAP recorder stores it in a Schema record:
// idl/common.idl followed by the type's own file, every preprocessor line removed.
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

export const REPO_ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..", "..", "..");
export const IDL_DIR = path.join(REPO_ROOT, "idl");

/** Removes the #include/#ifndef/#define/#endif lines (and any other preprocessor line). */
export function stripPreprocessor(text) {
  return text
    .split("\n")
    .filter((line) => !/^\s*#/.test(line))
    .join("\n");
}

/** Schema data for a type defined in `file` (e.g. "robot.idl"). */
export function schemaText(file, dir = IDL_DIR) {
  const common = stripPreprocessor(fs.readFileSync(path.join(dir, "common.idl"), "utf8"));
  if (file === "common.idl") return common;
  const own = stripPreprocessor(fs.readFileSync(path.join(dir, file), "utf8"));
  return `${common}\n${own}`;
}

/** The topic types the viewer knows, with the IDL file that defines each. */
export const TYPES = {
  "foothold::msg::RobotState": "robot.idl",
  "foothold::msg::JointCommand": "robot.idl",
  "foothold::msg::WalkingStatus": "walking.idl",
  "foothold::msg::WalkingReference": "walking.idl",
  "foothold::msg::WalkingCommand": "walking.idl",
  "foothold::msg::ContactSet": "contact.idl",
  "foothold::msg::ComponentStatus": "executor.idl",
};

/** Tiny argv parser: --key value pairs and bare positionals. */
export function parseArgs(argv, flags = []) {
  const out = { _: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a.startsWith("--")) {
      const key = a.slice(2);
      if (flags.includes(key)) out[key] = true;
      else if (i + 1 < argv.length) out[key] = argv[++i];
      else throw new Error(`option ${a} needs a value`);
    } else out._.push(a);
  }
  return out;
}
