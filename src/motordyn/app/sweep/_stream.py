"""Running a sweep's cells on an executor: rows as they finish, a tqdm bar, a resumable log."""

from __future__ import annotations

import concurrent.futures as cf
import json
import sys
from pathlib import Path


def _key(cell):
    return tuple(sorted(cell.items()))


def read_log(path):
    """The cells already finished in a sweep's JSON-lines log.

    Parameters
    ----------
    path : str or Path
        A file written by :func:`motordyn.app.sweep.run` with ``out=path``: one JSON object
        ``{"cell": <run_cell kwargs>, "row": <run_cell result>}`` per line.  A missing file
        is an empty log; a last line without its newline (cut short by a kill) is ignored.

    Returns
    -------
    dict
        ``tuple(sorted(cell.items())) -> row``; a cell logged twice keeps its last row.

    Raises
    ------
    ValueError
        If a complete line is not such an object (the file is not a sweep log).
    """
    path = Path(path)
    if not path.exists():
        return {}
    *lines, _partial = path.read_text(encoding="utf-8").split("\n")   # no newline yet: cut short
    done = {}
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            done[_key(rec["cell"])] = rec["row"]
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f"out={str(path)!r}: line {k + 1} is not a sweep log record "
                             f"({{'cell': ..., 'row': ...}}): {exc}") from None
    return done


def execute(fn, todo, executor, progress=None, out=None, desc="sweep"):
    """Run ``fn(**cell)`` for each cell, streaming each result to a log as it finishes.

    Parameters
    ----------
    fn : callable
        Picklable task (a module-level function), called with a cell's keyword arguments.
    todo : list of dict
        The cells, JSON-serializable keyword dicts.
    executor : concurrent.futures.Executor or "serial"
        Anything with ``submit`` returning :class:`concurrent.futures.Future` (a process pool,
        Dask's ``client.get_executor()``, ...), or ``"serial"`` for an in-process loop.
    progress : bool, optional
        tqdm bar advanced as each cell finishes (default: when stderr is a terminal).
    out : str or Path, optional
        JSON-lines log (see :func:`read_log`): each finished cell is appended and flushed at
        once; cells already in it are not run again, so a killed sweep resumes where it stopped.
    desc : str
        Label of the bar.

    Returns
    -------
    list of dict
        ``fn``'s results, in the order of ``todo`` (logged rows for the cells skipped).
    """
    done = read_log(out) if out is not None else {}
    rows = {k: done[_key(c)] for k, c in enumerate(todo) if _key(c) in done}
    pending = [k for k in range(len(todo)) if k not in rows]
    bar = None
    if sys.stderr.isatty() if progress is None else progress:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), initial=len(rows), desc=desc, unit="cell")
    log = None
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        log = open(out, "a+b")
        log.seek(0)
        log.truncate(log.read().rfind(b"\n") + 1)                # drop a line cut short
    futures = []
    try:
        if executor == "serial":
            finished = ((k, fn(**todo[k])) for k in pending)
        else:
            futures = {executor.submit(fn, **todo[k]): k for k in pending}
            finished = ((futures[f], f.result()) for f in cf.as_completed(futures))
        for k, row in finished:
            rows[k] = row
            if log is not None:
                log.write((json.dumps({"cell": todo[k], "row": row}) + "\n").encode())
                log.flush()
            if bar is not None:
                bar.update()
    finally:
        for f in futures:
            f.cancel()
        if log is not None:
            log.close()
        if bar is not None:
            bar.close()
    return [rows[k] for k in range(len(todo))]
