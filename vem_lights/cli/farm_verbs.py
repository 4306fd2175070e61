"""``python -m vem_lights farm render|submit-flamenco …``: batch renders of a baked rig on a
Dask farm (an embedded local cluster by default) or submitted to a Flamenco Manager.

Exit codes: 0 every frame asked for is in the output folder as a whole PNG; 1 error (bad
.blend, frames outside the scene, unreachable scheduler or manager, full disk: the message
names it); 3 the farm ran but some frames are missing (listed; rerun the same command to
render only those); 130 interrupted (frames already written are kept)."""
import sys

from ..core.pipeline.settings import DEFAULTS


def cmd_farm_render(args):
    from ..farm import dask_farm
    from .progress import Progress

    bar = Progress("farm")
    try:
        rep = dask_farm.render(args.blend, args.out, frames=args.frames, chunk=args.chunk,
                               scheduler=args.scheduler, workers=args.workers, engine=args.engine,
                               samples=args.samples, res=args.res, render_threads=args.render_threads,
                               connect_timeout=args.timeout, progress=bar)
    except KeyboardInterrupt:
        print("\ninterrupted; frames already written are kept, run the same command to finish",
              file=sys.stderr)
        return 130
    for key, err in sorted(rep["errors"].items()):
        if err != "cancelled":
            print(f"error: chunk {key}: {err}", file=sys.stderr)
    print(f"farm: {len(rep['rendered'])} frames rendered, {len(rep['skipped'])} already done, "
          f"{len(rep['missing'])} missing, on {rep['workers']} workers in {rep['wall_s']:.1f} s")
    print(f"output folder: {rep['out']}")
    if rep["missing"]:
        from ..farm.frames import format_ranges

        print(f"vem_lights farm render: frames not rendered: {format_ranges(rep['missing'])}", file=sys.stderr)
        if any("is full" in e for e in rep["errors"].values()):
            return 1
        return 3
    return 0


def cmd_farm_flamenco(args):
    from ..farm.flamenco import submit

    job = submit.submit(args.blend, args.manager, frames=args.frames, chunk=args.chunk,
                        out=args.out, engine=args.engine, samples=args.samples, res=args.res,
                        name=args.name, priority=args.priority, timeout=args.timeout)
    print(f"submitted Flamenco job {job.get('id', '?')} ({job.get('name', '')}) to {args.manager}: "
          f"status {job.get('status', '?')}")
    return 0


def _common(p, defaults):
    p.add_argument("blend", help="the baked rig .blend (at the same path on every farm machine)")
    p.add_argument("--frames", default="", help="1-240, 1,5,9 or 1-100:10 (default: the scene range)")
    p.add_argument("--chunk", type=int, default=defaults.farm_chunk,
                   help=f"frames per chunk: one .blend load per chunk (default {defaults.farm_chunk})")
    p.add_argument("--engine", choices=("cycles", "workbench", "eevee"), default="cycles")
    p.add_argument("--samples", type=int, default=defaults.farm_samples,
                   help=f"Cycles samples (default {defaults.farm_samples})")
    p.add_argument("--res", help="WIDTHxHEIGHT (default: the file's)")


def add_parsers(sub):
    d = DEFAULTS
    farm = sub.add_parser("farm", help="render a baked rig on a Dask farm, or submit it to Flamenco")
    fsub = farm.add_subparsers(dest="farm_command", required=True)

    r = fsub.add_parser("render", help="render on Dask: a scheduler, or an embedded local cluster")
    _common(r, d)
    r.add_argument("--out", default="frames", help="output folder, shared by the workers (default ./frames)")
    r.add_argument("--scheduler", default=d.farm_address,
                   help="Dask scheduler address, e.g. tcp://HOST:8786 (default: an embedded local cluster)")
    r.add_argument("--workers", type=int, default=0,
                   help="embedded cluster: worker processes (default: one per core, fewer if memory is short)")
    r.add_argument("--render-threads", type=int, default=0,
                   help="Cycles threads per worker (default: embedded cores / workers; scheduler: Blender's)")
    r.add_argument("--timeout", type=float, default=10.0, help="seconds to reach the scheduler (default 10)")
    r.set_defaults(func=cmd_farm_render)

    f = fsub.add_parser("submit-flamenco", help="submit the render as a job to a Flamenco Manager")
    _common(f, d)
    f.add_argument("--manager", required=True, help="Flamenco Manager URL, e.g. http://HOST:8080")
    f.add_argument("--out", required=True, help="output folder as the Flamenco workers see it")
    f.add_argument("--name", default="", help="job name (default: the .blend's name)")
    f.add_argument("--priority", type=int, default=50)
    f.add_argument("--timeout", type=float, default=10.0, help="HTTP timeout in seconds (default 10)")
    f.set_defaults(func=cmd_farm_flamenco)
