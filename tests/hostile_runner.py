"""Run hcvis command lines in this one process and report each one's outcome.

Used by tests/test_hostile_files.py in a subprocess: a crash of a C++ reader (SIGSEGV,
SIGABRT) kills this process, not pytest, and the test names the case that was running.
Each case's stderr is captured at the file-descriptor level, so VTK's own C++ output
counts as well as Python's.

    python3 tests/hostile_runner.py CASES.json
    CASES.json: [{"name": ..., "argv": [...], "output": path or null}, ...]
    prints one JSON line per case: {"name", "status", "stderr", "output_exists"}
"""

from __future__ import annotations

import json
import os
import sys
import tempfile


def main() -> int:
    # this checkout's hcvis, not whichever is installed
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from hcvis.cli import main as hcvis_main

    with open(sys.argv[1], encoding="utf-8") as fh:
        cases = json.load(fh)
    for case in cases:
        print(json.dumps({"started": case["name"]}), flush=True)
        with tempfile.TemporaryFile() as err:
            sys.stderr.flush()
            saved = os.dup(2)
            os.dup2(err.fileno(), 2)
            try:
                try:
                    status = hcvis_main(case["argv"])
                except SystemExit as exc:  # argparse
                    status = exc.code if isinstance(exc.code, int) else 2
                except BaseException as exc:  # a traceback: reported, not hidden
                    import traceback

                    traceback.print_exc()
                    status = f"raised {type(exc).__name__}"
                sys.stderr.flush()
            finally:
                os.dup2(saved, 2)
                os.close(saved)
            err.seek(0)
            text = err.read().decode("utf-8", "replace")
        output = case.get("output")
        print(json.dumps({
            "name": case["name"], "status": status, "stderr": text,
            "output_exists": bool(output) and os.path.exists(output),
        }), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
