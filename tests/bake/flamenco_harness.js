// Runs a Flamenco job type's compileJob under Node against the job-type API it calls:
// author.Task, author.Command, task.addCommand, job.addTask and frameChunker (written
// here after Flamenco's: frame ranges split into chunks of consecutive frames, each
// formatted as "a-b" runs joined by commas).  Prints the compiled tasks as JSON.
//   node flamenco_harness.js JOBTYPE.js SETTINGS.json
const fs = require("fs");
const vm = require("vm");

function parseFrames(text) {
  const frames = [];
  for (const part of String(text).split(",")) {
    const m = part.trim().match(/^(-?\d+)(?:\s*(?:-|\.\.)\s*(-?\d+))?$/);
    if (!m) throw `bad frame range ${text}`;
    const a = Number(m[1]), b = m[2] === undefined ? a : Number(m[2]);
    for (let f = a; f <= b; f++) if (!frames.includes(f)) frames.push(f);
  }
  return frames.sort((x, y) => x - y);
}

function runs(frames) {
  const out = [];
  let start = frames[0], prev = frames[0];
  for (const f of frames.slice(1).concat([null])) {
    if (f !== null && f === prev + 1) { prev = f; continue; }
    out.push(start === prev ? `${start}` : `${start}-${prev}`);
    start = prev = f;
  }
  return out.join(",");
}

function frameChunker(text, size) {
  const frames = parseFrames(text), chunks = [];
  for (let i = 0; i < frames.length; i += size) chunks.push(runs(frames.slice(i, i + size)));
  return chunks;
}

const tasks = [];
const author = {
  Task(name, type) {
    const task = { name, type, commands: [] };
    task.addCommand = (cmd) => task.commands.push(cmd);
    return task;
  },
  Command(type, parameters) { return { type, parameters }; },
};
const settings = JSON.parse(fs.readFileSync(process.argv[3], "utf8"));
const job = { settings, addTask: (t) => tasks.push(t) };
const context = vm.createContext({ author, frameChunker, console });
vm.runInContext(fs.readFileSync(process.argv[2], "utf8"), context);
try {
  context.compileJob(job);
} catch (err) {
  console.error(String(err));
  process.exit(3);
}
const jobType = vm.runInContext("JOB_TYPE", context);
console.log(JSON.stringify({ label: jobType.label, settings: jobType.settings.map((s) => s.key),
  tasks: tasks.map(({ name, type, commands }) => ({ name, type, commands })) }));
