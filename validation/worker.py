"""Run one mesher on one case in its own process: ``python -m validation.worker JOB.json``.

The job file names the tool (or ``"surface"`` to build the shared input
surface; ``"module"`` may give a tool module by its dotted path), the case,
the size value, the input surface file and the output
file. The worker writes ``points``/``cells`` (or ``points``/``triangles``) to
the ``.npz`` output and ``seconds``, ``options``, ``info`` to ``out + ".json"``;
on an exception it writes ``error`` there and exits with status 1. A crash
or a hang shows up in the parent as a signal or a timeout.
"""

import importlib
import json
import os
import sys
import traceback

import numpy as np

from .report import plain


def _write_json(path, data):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, default=plain)
    os.replace(tmp, path)


def run_job(job):
    """Do the job (a dict) and return what goes to the JSON sidecar."""
    from .cases import Case
    from .tools import load, surface

    case = Case(job["case"]["shape"], float(job["case"]["h"]))
    out = job["out"]
    if job["tool"] == "surface":
        s = surface.make(case)
        np.savez(out + ".tmp.npz", points=s["points"], triangles=s["triangles"])
        os.replace(out + ".tmp.npz", out)
        return {"seconds": s["seconds"], "options": s["options"]}
    inp = None
    if job.get("surface"):
        with np.load(job["surface"]) as z:
            inp = {"points": z["points"], "triangles": z["triangles"]}
    module = importlib.import_module(job["module"]) if job.get("module") else load(job["tool"])
    r = module.mesh(case, float(job["value"]), inp)
    np.savez(out + ".tmp.npz", points=np.asarray(r["points"], float), cells=np.asarray(r["cells"], np.int64))
    os.replace(out + ".tmp.npz", out)
    return {"seconds": r["seconds"], "options": r["options"], "info": r.get("info", {})}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    with open(argv[0]) as f:
        job = json.load(f)
    meta = job["out"] + ".json"
    try:
        _write_json(meta, run_job(job))
    except Exception as exc:  # any failure of a mesher becomes a row, not a crash
        message = str(exc).strip().splitlines()
        reason = f"{type(exc).__name__}: {message[0] if message else ''}".rstrip(": ")
        _write_json(meta, {"error": reason, "traceback": traceback.format_exc()})
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
