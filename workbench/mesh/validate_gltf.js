// Validate one glTF 2.0 file with the Khronos glTF validator (npm package gltf-validator)
// and print its report as JSON on stdout.
// Usage: node validate_gltf.js ASSET.glb PATH/TO/node_modules/gltf-validator
'use strict';
const fs = require('fs');
const path = require('path');

const [asset, validatorDir] = process.argv.slice(2);
if (!asset || !validatorDir) {
    console.error('usage: node validate_gltf.js ASSET.glb PATH/TO/gltf-validator');
    process.exit(2);
}
const validator = require(path.resolve(validatorDir));
const bytes = new Uint8Array(fs.readFileSync(asset));
const format = asset.toLowerCase().endsWith('.glb') ? 'glb' : 'gltf';
validator.validateBytes(bytes, {
    uri: path.basename(asset),
    format: format,
    maxIssues: 0,
    writeTimestamp: false,
    externalResourceFunction: (uri) => new Promise((resolve, reject) => {
        fs.readFile(path.resolve(path.dirname(asset), decodeURIComponent(uri)), (err, data) => {
            if (err) { reject(err.toString()); } else { resolve(new Uint8Array(data)); }
        });
    }),
}).then((report) => {
    process.stdout.write(JSON.stringify(report));
}, (error) => {
    console.error(String(error));
    process.exit(3);
});
