// Runs the Khronos glTF-Validator on each file named on the command line and prints
// a JSON array with each file's report (the validator's own report object).
"use strict";
const fs = require("fs");
const path = require("path");
const validator = require("gltf-validator");

async function report(file) {
  const data = new Uint8Array(fs.readFileSync(file));
  return validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 0,
    writeTimestamp: false,
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(uri))))),
  });
}

Promise.all(process.argv.slice(2).map(report)).then(
  (reports) => console.log(JSON.stringify(reports)),
  (error) => {
    console.error(String(error));
    process.exit(2);
  },
);
