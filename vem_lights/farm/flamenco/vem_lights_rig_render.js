// SPDX-License-Identifier: GPL-3.0-or-later
// Flamenco 3 job type "vem-lights-rig-render" (the name comes from this file's name): renders a
// vem-lights baked rig .blend in chunks of frames, with the same render settings as
// `python -m vem_lights render` and `farm render` (CPU Cycles, fixed seed, no denoiser, PNG
// named frame_NNNNN.png). Install: copy this file into the `scripts` folder next to the
// flamenco-manager executable, then submit with `python -m vem_lights farm submit-flamenco`.

const JOB_TYPE = {
    label: "VEM Lights Rig Render",
    description: "Render a baked VEM Lights rig in chunks (PNG frames, reproducible Cycles settings)",
    settings: [
        { key: "frames", type: "string", required: true,
          eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
          description: "Frames to render, e.g. '1-240', '1,5,9', '10-20,40'" },
        { key: "chunk_size", type: "int32", default: 10, propargs: { min: 1 },
          description: "Frames per render task (Blender starts and loads the file once per task)" },
        { key: "render_output_root", type: "string", subtype: "dir_path", required: true,
          visible: "submission", description: "Folder the frames are written to (frame_NNNNN.png)" },
        { key: "blendfile", type: "string", required: true, visible: "web",
          description: "Path of the baked rig .blend" },
        { key: "engine", type: "string", default: "CYCLES",
          choices: ["CYCLES", "BLENDER_EEVEE", "BLENDER_WORKBENCH"],
          description: "Render engine" },
        { key: "samples", type: "int32", default: 16, propargs: { min: 1 },
          description: "Cycles samples per pixel" },
        { key: "resolution_x", type: "int32", default: 0, propargs: { min: 0 },
          description: "Output width in pixels (0: the file's)" },
        { key: "resolution_y", type: "int32", default: 0, propargs: { min: 0 },
          description: "Output height in pixels (0: the file's)" },
    ]
};

const ENGINES = ["CYCLES", "BLENDER_EEVEE", "BLENDER_WORKBENCH"];

function compileJob(job) {
    const settings = job.settings;
    const chunkSize = settings.chunk_size || 10;
    if (chunkSize < 1) {
        throw `chunk_size ${chunkSize}: must be at least 1`;
    }
    if (ENGINES.indexOf(settings.engine || "CYCLES") < 0) {
        throw `engine "${settings.engine}": expected one of ${ENGINES.join(", ")}`;
    }
    if (!settings.blendfile) {
        throw "no blendfile setting: the baked rig .blend to render";
    }
    if (!settings.render_output_root) {
        throw "no render_output_root setting: the folder the frames go to";
    }
    const outputPattern = path.join(settings.render_output_root, "frame_#####");
    const setup = renderSetupExpr(settings);

    for (const chunk of contiguousChunks(settings.frames, chunkSize)) {
        const task = author.Task(`render-${chunk}`, "blender");
        task.addCommand(author.Command("blender-render", {
            exe: "{blender}",
            exeArgs: "{blenderArgs}",
            argsBefore: [],
            blendfile: settings.blendfile,
            args: [
                // After the file is loaded, before any frame: the render settings.
                "--python-expr", setup,
                "--render-output", outputPattern,
                "--render-format", "PNG",
                // frameChunker gives "A-B" ranges (and "A,B" pairs); Blender wants "A..B".
                "--render-frame", chunk.replace(/(\d)-/g, "$1.."),
            ],
        }));
        job.addTask(task);
    }
}

// Chunks of at most chunkSize frames that never span a gap, cut as the Dask farm cuts them
// (farm/frames.py chunk_frames), so a task of either farm is one run of consecutive frames.
function contiguousChunks(frames, chunkSize) {
    const single = frameChunker(frames, 1).map((f) => parseInt(f, 10));
    const chunks = [];
    let start = 0;
    for (let i = 1; i <= single.length; i++) {
        if (i === single.length || single[i] !== single[i - 1] + 1) {
            chunks.push(...frameChunker(`${single[start]}-${single[i - 1]}`, chunkSize));
            start = i;
        }
    }
    return chunks;
}

// The Python run in Blender before rendering: the settings vem_lights.blender.render_frames
// .configure applies (a contract test checks that both give the same scene settings).
function renderSetupExpr(settings) {
    const engine = settings.engine || "CYCLES";
    const lines = [
        "import bpy",
        "s = bpy.context.scene",
        `s.render.engine = '${engine}'`,
    ];
    if (engine === "CYCLES") {
        lines.push(
            "s.cycles.device = 'CPU'",
            `s.cycles.samples = ${Math.max(1, Math.floor(settings.samples || 16))}`,
            "s.cycles.use_denoising = False",
            "s.cycles.seed = 1",
            "s.cycles.use_animated_seed = False",
        );
    }
    const w = Math.floor(settings.resolution_x || 0), h = Math.floor(settings.resolution_y || 0);
    if (w > 0 && h > 0) {
        lines.push(`s.render.resolution_x = ${w}`, `s.render.resolution_y = ${h}`,
                   "s.render.resolution_percentage = 100");
    }
    lines.push("s.render.image_settings.file_format = 'PNG'", "s.render.use_file_extension = True");
    return lines.join("; ");
}
