// SPDX-License-Identifier: GPL-3.0-or-later
// Glint bake: a Flamenco job type that bakes a .blend's Glint oceans to EXR, a chunk of
// frames a task, with the installed extension's own command line:
//   blender -b -y -c glint bake FILE.blend --frames A-B --out OUTPUT
// Put this file in the Manager's scripts/ folder. Each task is atomic per frame and skips
// frames that are up to date, so a failed task is simply requeued.

const JOB_TYPE = {
  label: "Glint Bake",
  description: "Bake Glint's antialiased ocean glints to multilayer EXR",
  settings: [
    {
      key: "frames",
      type: "string",
      required: true,
      eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
      evalInfo: { showLinkButton: true, description: "Scene frame range" },
      description: "Frames to bake, for example '1-240' or '1-10, 20-30'",
    },
    {
      key: "chunk_size",
      type: "int32",
      default: 10,
      propargs: { min: 1, max: 150 },
      description: "Frames one task bakes",
      visible: "submission",
    },
    {
      key: "output",
      type: "string",
      subtype: "file_path",
      required: true,
      default: "//glint/glint_####.exr",
      description: "Output pattern; a run of '#' is the padded frame number",
      visible: "submission",
    },
    {
      key: "blendfile",
      type: "string",
      required: true,
      eval: "bpy.data.filepath",
      description: "The .blend to bake",
      visible: "web",
    },
  ],
};

function compileJob(job) {
  const settings = job.settings;
  const size = Number(settings.chunk_size);
  if (!Number.isInteger(size) || size < 1 || size > 150) {
    throw `chunk_size must be a whole number from 1 to 150, not ${settings.chunk_size}`;
  }
  if (!settings.blendfile) {
    throw "no .blend file given";
  }
  const chunks = frameChunker(settings.frames, size);
  for (const chunk of chunks) {
    const frames = String(chunk).replace(/\.\./g, "-").replace(/\s+/g, "");
    const task = author.Task(`glint-bake-${frames}`, "blender");
    task.addCommand(author.Command("blender-render", {
      exe: "{blender}",
      exeArgs: "{blenderArgs}",
      argsBefore: ["-c", "glint", "bake"],
      blendfile: settings.blendfile,
      args: ["--frames", frames, "--out", settings.output],
    }));
    job.addTask(task);
  }
}
