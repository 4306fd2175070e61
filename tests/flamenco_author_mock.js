// Contract harness (not Flamenco): runs a Flamenco 3 job compiler script in Node against a mock
// of the globals Flamenco documents for such scripts: author.Task(name, type) with addCommand /
// addDependency, author.Command(name, parameters), frameChunker(range, chunkSize), path.join /
// basename / dirname / stem, print, alert, formatTimestampLocal, and job.addTask / job.settings.
//   node flamenco_author_mock.js SCRIPT.js jobtype            -> JOB_TYPE as JSON
//   node flamenco_author_mock.js SCRIPT.js compile JOB.json   -> {"tasks": [...]} or {"error": "..."}
"use strict";
const fs = require("fs");
const vm = require("vm");
const nodePath = require("path").posix;

function explode(range) {
    const frames = new Set();
    const text = String(range).trim().split("..").join("-");
    if (!text) throw `invalid range "${range}": empty range`;
    for (const part of text.split(",")) {
        const ends = part.split("-");
        const num = (s) => {
            if (!/^\s*\d+\s*$/.test(s)) throw `invalid range "${range}": ${part}`;
            return parseInt(s, 10);
        };
        if (ends.length === 1) frames.add(num(ends[0]));
        else if (ends.length === 2) { for (let f = num(ends[0]); f <= num(ends[1]); f++) frames.add(f); }
        else throw `invalid range "${range}": ${part}`;
    }
    return [...frames].sort((a, b) => a - b);
}

function merge(frames) {   // consecutive frames -> "A-B"; a pair is "A,B"; a single "A"
    const out = [];
    let start = frames[0], prev = frames[0];
    const flush = (a, b) => {
        if (a === b) out.push(`${a}`);
        else if (a + 1 === b) out.push(`${a}`, `${b}`);
        else out.push(`${a}-${b}`);
    };
    for (const f of frames.slice(1)) {
        if (f > prev + 1) { flush(start, prev); start = f; }
        prev = f;
    }
    flush(start, prev);
    return out.join(",");
}

function frameChunker(range, chunkSize) {
    if (!(chunkSize >= 1)) throw `invalid chunk size, must be positive number: ${chunkSize}`;
    const frames = explode(range);
    if (!frames.length) throw `invalid range "${range}": empty range`;
    const chunks = [];
    for (let i = 0; i < frames.length; i += chunkSize) chunks.push(merge(frames.slice(i, i + chunkSize)));
    return chunks;
}

let nextId = 0;
const author = {
    Task(name, type) {
        name = String(name || "").trim(); type = String(type || "").trim();
        if (!name) throw "author.Task(name, type): name is required";
        if (!type) throw "author.Task(name, type): type is required";
        const task = { uuid: `task-${nextId++}`, name, type, priority: 50, commands: [], dependencies: [] };
        task.addCommand = (cmd) => { task.commands.push(cmd); };
        task.addDependency = (dep) => { task.dependencies.push(dep.uuid); };
        return task;
    },
    Command(name, parameters) { return { name, parameters }; },
};

const path = {
    join: (...p) => nodePath.join(...p),
    basename: (p) => nodePath.basename(p),
    dirname: (p) => nodePath.dirname(p),
    stem: (p) => nodePath.basename(p, nodePath.extname(p)),
};

const [script, mode, jobFile] = process.argv.slice(2);
const logs = [];
const context = vm.createContext({
    author, path, frameChunker, print: (...a) => logs.push(a.map(String).join(" ")),
    alert: (...a) => logs.push("ALERT " + a.join(" ")),
    formatTimestampLocal: (d) => new Date(d).toISOString().replace(/[-:]/g, "").slice(0, 15),
});
vm.runInContext(fs.readFileSync(script, "utf8"), context, { filename: script });
const out = (obj) => process.stdout.write(JSON.stringify(obj) + "\n");

if (mode === "jobtype") {
    out(vm.runInContext("JOB_TYPE", context));
} else if (mode === "compile") {
    const submitted = JSON.parse(fs.readFileSync(jobFile, "utf8"));
    const job = { name: submitted.name, created: new Date(0), priority: submitted.priority,
                  settings: submitted.settings, metadata: submitted.metadata || {}, tasks: [] };
    job.addTask = (t) => { job.tasks.push(t); };
    try {
        vm.runInContext("compileJob", context)(job);
        out({ tasks: job.tasks.map(({ uuid, name, type, priority, commands, dependencies }) =>
            ({ uuid, name, type, priority, commands, dependencies })), logs });
    } catch (e) {
        out({ error: String(e), logs });
    }
} else {
    process.stderr.write("usage: flamenco_author_mock.js SCRIPT (jobtype | compile JOB.json)\n");
    process.exit(2);
}
